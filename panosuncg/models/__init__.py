"""The models stage: the ACCV 2018 self-supervised 360 depth and pose baseline (PyTorch).

- :mod:`~panosuncg.models.networks`: :class:`DepthPoseModel` (DispNet + PoseNet on cube or
  equirect inputs); :mod:`~panosuncg.models.losses`: the training losses;
- :mod:`~panosuncg.models.options`: :class:`TrainConfig` and the packaged configs;
- :mod:`~panosuncg.models.trainer`: ``panosuncg train``; :mod:`~panosuncg.models.predict`:
  the shipped weights and a submission from a dataset;
- :mod:`~panosuncg.models.synthetic`: analytic box rooms, the trainer's synthetic dataset.

Names are loaded on first use, so importing the package does not load torch.
"""

from __future__ import annotations

from panosuncg._lazy import lazy_exports

__all__ = [
    "DepthPoseModel", "LossWeights", "TrainConfig", "build_model", "compute_losses",
    "load_config", "load_model", "predict_dataset", "shipped_weights",
]
__getattr__, __dir__ = lazy_exports(globals(), {
    "networks": ("DepthPoseModel",),
    "losses": ("LossWeights", "compute_losses"),
    "options": ("TrainConfig", "load_config"),
    "trainer": ("build_model",),
    "predict": ("load_model", "predict_dataset", "shipped_weights"),
})
