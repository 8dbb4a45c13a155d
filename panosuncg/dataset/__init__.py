"""The dataset stage: build, run, describe, check and read a built dataset (SPEC section 5).

- :mod:`~panosuncg.dataset.config`: :class:`BuildConfig`, the whole pipeline's settings, and
  the build presets (``load_build_config``);
- :mod:`~panosuncg.dataset.build`: the builder (scenes -> trajectories -> frames) and its
  local / Dask runners;
- :mod:`~panosuncg.dataset.manifest`: ``dataset.json`` written and read, and the on-disk
  frame layout (:func:`frame_path`, :func:`list_frames`, splits);
- :mod:`~panosuncg.dataset.check`: ``panosuncg check``; :mod:`~panosuncg.dataset.reader`:
  :class:`PanoSequenceDataset`, the PyTorch snippet reader.

Names are loaded on first use, so the builder and the manifest need no torch.
"""

from __future__ import annotations

from panosuncg._lazy import lazy_exports

__all__ = [
    "BuildConfig", "PanoSequenceDataset", "check_dataset", "frame_path", "list_frames",
    "load_build_config", "make_manifest", "read_manifest", "read_split_file", "resize_image",
    "resize_nearest", "scene_trajectories", "split_scenes",
]
__getattr__, __dir__ = lazy_exports(globals(), {
    "config": ("BuildConfig", "load_build_config"),
    "manifest": ("make_manifest", "read_manifest", "read_split_file", "split_scenes", "scene_trajectories", "frame_path", "list_frames"),
    "check": ("check_dataset",),
    "reader": ("PanoSequenceDataset",),
    "transforms": ("resize_image", "resize_nearest"),
})
