"""The models stage: the ACCV 2018 self-supervised 360 depth and pose baseline (PyTorch).

- :mod:`~panosuncg.models.networks`: :class:`DepthPoseModel` (DispNet + PoseNet on cube or
  equirect inputs); :mod:`~panosuncg.models.losses`: the training losses;
- :mod:`~panosuncg.models.options`: :class:`TrainConfig` and the packaged configs;
- :mod:`~panosuncg.models.trainer`: ``panosuncg train``; :mod:`~panosuncg.models.predict`:
  the shipped weights and a submission from a dataset;
- :mod:`~panosuncg.models.synthetic`: a synthetic room dataset for fast tests.

Names are loaded on first use, so importing the package does not load torch.
"""

from __future__ import annotations

import importlib

_WHERE = {
    "DepthPoseModel": "networks",
    "LossWeights": "losses",
    "compute_losses": "losses",
    "TrainConfig": "options",
    "load_config": "options",
    "build_model": "trainer",
    "load_model": "predict",
    "predict_dataset": "predict",
    "shipped_weights": "predict",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
