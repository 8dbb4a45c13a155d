"""``dataset.json``: the manifest of a built dataset (SPEC section 5), schema version 1.

Keys (all always present)::

    {
      "schema": 1,
      "generator": {"name": "panosuncg", "version": "0.1.0"},
      "config": {...},                 # the full BuildConfig (panosuncg.render.config)
      "resolved": {"scene": {...}, "trajectory": {...}},  # SceneConfig / TrajectoryConfig
                                       # the build used, presets expanded
      "classes": [{"id": 0, "name": "unknown"}, ...],     # semantic class table
      "splits": {"train": ["scene_00000", ...], "val": [...], "test": [...]},
      "scenes": {"scene_00000": {"seed": 0, "split": "train",
                                 "trajectories": ["traj_00", ...]}},
      "trajectories": {"scene_00000/traj_00": {"frames": 8, "height": 64, "width": 128,
                                              "camera": "equirect"}},
      "modalities": ["rgb", "depth", "normal", "semantic", "instance"],
      "files": {"scene_00000/traj_00/rgb/000000.png": "<sha256 hex>", ...}
    }

``files`` lists every file of the dataset except ``dataset.json`` itself, by path
relative to the dataset root with ``/`` separators. For ``camera = "cubemap"`` frames
are ``height/2 x 3*height`` strips of six faces (``width`` = 6 * face size) in the
paper's order. The manifest holds no timings or host names, so two builds of the same
config give byte-identical manifests when their files are identical.
"""

from __future__ import annotations

import os
from pathlib import Path

from panosuncg import __version__
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_json

SCHEMA_VERSION = 1
MANIFEST = "dataset.json"
KEYS = ("schema", "generator", "config", "resolved", "classes", "splits", "scenes", "trajectories", "modalities", "files")


def make_manifest(
    config: dict,
    resolved: dict,
    classes: list[dict],
    splits: dict[str, list[str]],
    scenes: dict[str, dict],
    trajectories: dict[str, dict],
    modalities: list[str],
    files: dict[str, str],
) -> dict:
    """Assemble a schema-1 manifest (see module docstring); ``files`` is sorted by path."""
    return {
        "schema": SCHEMA_VERSION,
        "generator": {"name": "panosuncg", "version": __version__},
        "config": config,
        "resolved": resolved,
        "classes": classes,
        "splits": {k: list(splits.get(k, [])) for k in ("train", "val", "test")},
        "scenes": scenes,
        "trajectories": trajectories,
        "modalities": list(modalities),
        "files": dict(sorted(files.items())),
    }


def read_manifest(dataset: str | os.PathLike) -> dict:
    """Load and sanity-check ``DATASET/dataset.json``; raises PanosuncgError naming the problem."""
    path = Path(dataset) / MANIFEST
    m = read_json(path)
    missing = [k for k in KEYS if k not in m]
    if missing:
        raise PanosuncgError(f"manifest lacks keys {missing}", path)
    if m["schema"] != SCHEMA_VERSION:
        raise PanosuncgError(f"manifest schema {m['schema']} is not supported (expected {SCHEMA_VERSION})", path)
    return m
