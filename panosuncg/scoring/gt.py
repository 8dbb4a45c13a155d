"""Ground-truth access for scoring: the only module that knows the dataset layout.

Reads ``DATASET/dataset.json`` (SPEC section 5): ``splits`` names the scenes of
each split, ``trajectories`` gives frame counts and image sizes. Without a
``trajectories`` table the trajectories are found by listing
``<scene>/*/depth/NNNNNN.exr`` for the split's scenes. Depth comes from
``<scene>/<traj>/depth/NNNNNN.exr`` (float32 range, channel "Y"), poses from
``<scene>/<traj>/poses.txt`` (TUM, camera-to-world).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_depth_exr, read_json, sha256_file
from panosuncg.scoring.problems import Problems

MANIFEST = "dataset.json"
FRAME_RE = re.compile(r"([0-9]{6})\.exr")  # full match, ASCII digits


@dataclass(frozen=True)
class TrajectoryGT:
    """One ground-truth trajectory: ``frames`` equirect depth maps of ``height x width``."""

    scene: str
    traj: str
    frames: int
    height: int
    width: int

    @property
    def key(self) -> str:
        return f"{self.scene}/{self.traj}"


@dataclass(frozen=True)
class GroundTruth:
    """The ground truth of one split.

    Attributes:
        root: dataset directory. split: ``"train"``, ``"val"`` or ``"test"``.
        manifest_sha256: sha256 of the ``dataset.json`` file's bytes.
        trajectories: ``{"scene/traj": TrajectoryGT}`` sorted by key.
        splits: ``{split: [scene ids]}`` of the whole dataset (to name a wrong split).
    """

    root: Path
    split: str
    manifest_sha256: str
    trajectories: dict[str, TrajectoryGT]
    splits: dict[str, list[str]]

    @property
    def scenes(self) -> list[str]:
        return list(self.splits[self.split])

    @property
    def frames(self) -> int:
        return sum(t.frames for t in self.trajectories.values())

    def depth_path(self, key: str, index: int) -> Path:
        return self.root / key / "depth" / f"{index:06d}.exr"

    def poses_path(self, key: str) -> Path:
        return self.root / key / "poses.txt"

    def read_depth(self, key: str, index: int) -> np.ndarray:
        """Range depth [H, W] float32 metres (0 = no depth); raises PanosuncgError if unusable."""
        t = self.trajectories[key]
        path = self.depth_path(key, index)
        if not path.is_file():
            raise PanosuncgError("ground-truth depth missing", path)
        d = read_depth_exr(path)
        if d.shape != (t.height, t.width):
            raise PanosuncgError(f"ground-truth depth is {d.shape[0]}x{d.shape[1]}, manifest says {t.height}x{t.width}", path)
        return d

    def read_poses(self, key: str) -> np.ndarray:
        """Ground-truth T_wc [N, 4, 4] float64 with N = the trajectory's frame count."""
        from panosuncg.geometry import read_tum

        path = self.poses_path(key)
        _, T = read_tum(path)
        if len(T) != self.trajectories[key].frames:
            raise PanosuncgError(f"{len(T)} ground-truth poses for {self.trajectories[key].frames} frames", path)
        return T


def _exr_size(path: Path) -> tuple[int, int]:
    import OpenEXR

    try:
        with OpenEXR.File(str(path), header_only=True) as f:
            lo, hi = f.header()["dataWindow"]
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError
        raise PanosuncgError(f"unreadable EXR header ({exc})", path) from None
    return int(hi[1] - lo[1] + 1), int(hi[0] - lo[0] + 1)


def _list_trajectories(root: Path, scenes: list[str], problems: Problems) -> dict[str, TrajectoryGT]:
    """Fallback without a manifest ``trajectories`` table: list ``<scene>/*/depth/*.exr``."""
    out = {}
    for scene in scenes:
        for depth_dir in sorted((root / scene).glob("*/depth")):
            idx = sorted(int(m.group(1)) for p in depth_dir.iterdir() if (m := FRAME_RE.fullmatch(p.name)))
            if not idx:
                continue
            if idx != list(range(len(idx))):
                problems.add(depth_dir, f"ground-truth frames are not numbered 000000..{len(idx) - 1:06d}")
                continue
            h, w = _exr_size(depth_dir / "000000.exr")
            t = TrajectoryGT(scene, depth_dir.parent.name, len(idx), h, w)
            out[t.key] = t
    return out


def load_ground_truth(root: str | os.PathLike, split: str = "test") -> GroundTruth:
    """Read the manifest of the dataset at ``root`` and the trajectories of ``split``.

    Raises:
        PanosuncgError naming ``dataset.json`` (or a depth folder) when the split is
        unknown or empty, or a trajectory entry is unusable.
    """
    root = Path(root)
    path = root / MANIFEST
    if not root.is_dir():
        raise PanosuncgError("ground-truth dataset directory not found", root)
    manifest = read_json(path)
    splits = manifest.get("splits")
    if not isinstance(splits, dict) or not all(isinstance(v, list) for v in splits.values()):
        raise PanosuncgError("manifest has no 'splits' table {split: [scene ids]}", path)
    if split not in splits:
        raise PanosuncgError(f"unknown split {split!r} (the manifest has {sorted(splits)})", path)
    scenes = [str(s) for s in splits[split]]
    if not scenes:
        raise PanosuncgError(f"split {split!r} has no scenes", path)
    problems = Problems()
    table = manifest.get("trajectories")
    if isinstance(table, dict):
        trajectories = {}
        wanted = set(scenes)
        for key in sorted(table):
            entry = table[key]
            scene, _, traj = key.partition("/")
            if scene not in wanted:
                continue
            if not isinstance(entry, dict) or not isinstance(entry.get("frames"), int) or entry["frames"] < 1:
                problems.add(path, f"trajectories[{key!r}] needs a positive integer 'frames'")
                continue
            if entry.get("camera", "equirect") != "equirect":
                problems.add(path, f"trajectories[{key!r}] is a {entry['camera']!r} render; scoring needs equirect ground truth")
                continue
            if isinstance(entry.get("height"), int) and isinstance(entry.get("width"), int):
                h, w = entry["height"], entry["width"]
            else:
                h, w = _exr_size(root / key / "depth" / "000000.exr")
            trajectories[key] = TrajectoryGT(scene, traj, entry["frames"], h, w)
    else:
        trajectories = _list_trajectories(root, scenes, problems)
    problems.raise_if_any("ground truth unusable")
    if not trajectories:
        raise PanosuncgError(f"split {split!r} has no trajectories with depth", path)
    return GroundTruth(root, split, sha256_file(path), trajectories, {k: [str(s) for s in v] for k, v in splits.items()})
