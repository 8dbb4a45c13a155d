"""Trivial reference submissions: the floor every method must clear.

``constant``: every pixel at the same depth (median alignment makes the constant
irrelevant) and no camera motion (identity poses).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import atomic_path, write_json
from panosuncg.geometry import write_tum
from panosuncg.scoring.gt import load_ground_truth


def write_constant_submission(gt_root: str | os.PathLike, out: str | os.PathLike, split: str = "test", depth_m: float = 1.0) -> Path:
    """Write the constant-depth, zero-motion submission for ``split`` of a dataset.

    Returns:
        ``out`` (a new directory in SPEC section 6 layout).
    """
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise PanosuncgError("submission output already exists and is not empty", out)
    gt = load_ground_truth(gt_root, split)
    write_json(out / "meta.json", {"method": "constant depth, zero motion", "depth_scale": "relative"})
    for key, t in gt.trajectories.items():
        depth = np.full((t.height, t.width), depth_m, np.float32)
        for f in range(t.frames):
            with atomic_path(out / key / "depth" / f"{f:06d}.npy") as tmp:
                np.save(tmp, depth, allow_pickle=False)
        write_tum(out / key / "poses.txt", np.arange(t.frames) / 5.0, np.repeat(np.eye(4)[None], t.frames, 0))
    return out
