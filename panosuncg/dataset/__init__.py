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

import importlib

_WHERE = {
    "BuildConfig": "config",
    "load_build_config": "config",
    "make_manifest": "manifest",
    "read_manifest": "manifest",
    "read_split_file": "manifest",
    "split_scenes": "manifest",
    "scene_trajectories": "manifest",
    "frame_path": "manifest",
    "list_frames": "manifest",
    "check_dataset": "check",
    "PanoSequenceDataset": "reader",
    "resize_image": "transforms",
    "resize_nearest": "transforms",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
