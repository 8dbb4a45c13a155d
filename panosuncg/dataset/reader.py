"""PyTorch dataset of training snippets from a built dataset (SPEC section 5)."""

from __future__ import annotations

import os
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import Dataset

from panosuncg.dataset.manifest import (
    REQUIRED_MODALITIES,
    frame_path,
    list_frames,
    read_manifest,
    scene_trajectories,
    split_scenes,
)
from panosuncg.dataset.transforms import resize_image, resize_nearest
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import atomic_path, read_depth_exr, read_normal_exr, read_png
from panosuncg.geometry import equi_to_cube, invert_pose_np, read_tum

OPTIONAL_MODALITIES = ("normal", "semantic", "instance")
MODES = ("equirect", "cube")


@dataclass(frozen=True)
class _Trajectory:
    scene: str
    traj: str
    height: int
    width: int
    poses: np.ndarray  # [N, 4, 4] float64 T_wc, ground truth
    poses_noisy: np.ndarray  # [N, 4, 4] float64 T_wc, poses_noisy.txt


class PanoSequenceDataset(Dataset):
    """Snippets of consecutive 360-degree frames with ground-truth depth and motion.

    A snippet is ``snippet`` frames ``t + (k - snippet // 2) * stride``, k = 0..S-1, of
    one trajectory; the target frame t is at index ``S // 2``. Items are dicts:

    - ``"rgb"``: float32 sRGB values / 255 in [0, 1] (not linearised, as SfMLearner),
      [S, 3, H, W] (``mode="equirect"``) or [S, 6, 3, w, w] (``mode="cube"``, w = H/2,
      faces in the paper's order back, down, front, left, right, up).
    - ``"depth"``: float32 [1, H, W] (cube: [6, 1, w, w]) target range depth, metres,
      0 = invalid; ``"valid"``: bool, same shape, ``depth > 0``.
    - ``"pose_gt"``: float32 [S, 4, 4], ``T_src_tgt = inv(T_w_src) @ T_w_tgt`` per snippet
      frame (maps target-camera points into that frame's camera); identity at ``S // 2``.
      ``"pose_noisy"``: the same from ``poses_noisy.txt``.
    - ``"scene"``, ``"traj"``: str; ``"frames"``: int64 [S] frame indices.
    - with ``modalities``: ``"normal"`` float32 [3, H, W] (cube: [6, 3, w, w]) unit normals
      in the target camera frame (not the face frame); ``"semantic"``, ``"instance"``
      int64 [1, H, W] (cube: [6, 1, w, w]); all of the target frame.

    Resizing to ``height`` (see :mod:`panosuncg.dataset.transforms`): RGB by pixel-block
    area averaging (antialiased bilinear for non-integer factors), depth, normals and
    labels by nearest neighbour; ``valid`` is recomputed from the resized depth. Cube
    mode converts the resized equirect frame (the geometry module's ``equi_to_cube``:
    bilinear for RGB, nearest for the rest), so it equals converting the equirect item.

    Files are decoded in ``__getitem__``, i.e. in DataLoader workers. ``cache=True``
    keeps every decoded, resized frame in memory (per process: each worker has its
    own); a directory path caches them as ``.npy`` files shared by workers and runs,
    keyed by the source file's sha256 from the manifest, so edited data is never
    served stale.

    Args:
        root: dataset directory (holding ``dataset.json``).
        split: ``"train"``, ``"val"`` or ``"test"``.
        snippet: frames per item S >= 1. stride: frame step between them >= 1.
        height: training height (even; width = 2 * height), None for native.
        mode: ``"equirect"`` or ``"cube"``.
        modalities: extra target-frame modalities from ``("normal", "semantic", "instance")``.
        cache: False, True (memory) or a directory (disk).
        subset: None; an int n (n snippets evenly spaced over the split); or scene ids /
            ``"scene/traj"`` keys to keep.
    Raises:
        PanosuncgError for a missing split, a scene of the split without trajectories or
        frames, a frame missing from a trajectory, or disagreement between the files and
        dataset.json (a manifest mismatch), naming the file.
    """

    def __init__(self, root: str | os.PathLike, split: str = "train", snippet: int = 3, stride: int = 1,
                 height: int | None = None, mode: str = "equirect", modalities: Collection[str] = (),
                 cache: bool | str | os.PathLike = False, subset: int | Collection[str] | None = None):
        if snippet < 1 or stride < 1:
            raise PanosuncgError(f"snippet and stride must be >= 1, got {snippet} and {stride}")
        if mode not in MODES:
            raise PanosuncgError(f"mode must be one of {MODES}, got {mode!r}")
        if height is not None and (height < 2 or height % 2):
            raise PanosuncgError(f"height must be an even number >= 2, got {height}")
        bad = [m for m in modalities if m not in OPTIONAL_MODALITIES]
        if bad:
            raise PanosuncgError(f"unknown modalities {bad}; choose from {OPTIONAL_MODALITIES}")
        self.root = Path(root)
        self.split, self.snippet, self.stride, self.height, self.mode = split, snippet, stride, height, mode
        self.modalities = tuple(modalities)
        manifest = read_manifest(self.root)
        lacking = [m for m in self.modalities if m not in manifest["modalities"]]
        if lacking:
            raise PanosuncgError(f"modalities {lacking} are not in this dataset (it has {manifest['modalities']})",
                                 self.root / "dataset.json")
        self._sha: dict[str, str] = manifest["files"]
        keys = self._trajectory_keys(manifest, split_scenes(self.root, split, manifest), subset)
        self._trajs = [self._load_trajectory(manifest, key) for key in keys]
        self._offsets = (np.arange(snippet) - snippet // 2) * stride
        lo, hi = int(self._offsets[0]), int(self._offsets[-1])
        self._samples: list[tuple[int, int]] = [  # (trajectory index, target frame)
            (i, t) for i, tr in enumerate(self._trajs) for t in range(-lo, len(tr.poses) - hi)
        ]
        if isinstance(subset, int):
            if subset < 1:
                raise PanosuncgError(f"subset must be >= 1 snippets, got {subset}")
            pick = np.unique(np.linspace(0, len(self._samples) - 1, min(subset, len(self._samples))).round().astype(int))
            self._samples = [self._samples[i] for i in pick] if self._samples else []
        if not self._samples:
            raise PanosuncgError(f"split {split!r} has no snippets of {snippet} frames with stride {stride} "
                                 "(trajectories too short)", self.root)
        if cache is True:
            self._memory: dict | None = {}
            self._cache_dir = None
        else:
            self._memory = None
            self._cache_dir = Path(cache) / f"h{height or 'native'}_{mode}" if cache else None

    def _trajectory_keys(self, manifest: dict, scenes: list[str], subset) -> list[str]:
        if not scenes:
            raise PanosuncgError(f"split {self.split!r} lists no scenes", self.root / "splits" / f"{self.split}.txt")
        keys = []
        for scene in scenes:
            trajs = scene_trajectories(manifest, scene)
            if not trajs:
                raise PanosuncgError(f"scene {scene} of split {self.split!r} has no trajectories in dataset.json",
                                     self.root / "dataset.json")
            keys += [f"{scene}/{t}" for t in trajs]
        if subset is not None and not isinstance(subset, int):
            wanted = {subset} if isinstance(subset, str) else set(subset)
            unknown = sorted(wanted - set(keys) - set(scenes))
            if unknown:
                raise PanosuncgError(f"subset names {unknown} are not scenes or trajectories of split {self.split!r}")
            keys = [k for k in keys if k in wanted or k.split("/")[0] in wanted]
        return keys

    def _load_trajectory(self, manifest: dict, key: str) -> _Trajectory:
        info = manifest["trajectories"][key]
        scene, traj = key.split("/")
        if info["camera"] != "equirect":
            raise PanosuncgError(f"trajectory {key} was rendered as {info['camera']!r}; "
                                 "PanoSequenceDataset reads equirect datasets (use mode='cube' to get cubemaps)",
                                 self.root / "dataset.json")
        n = info["frames"]
        frames = list_frames(self.root, scene, traj, REQUIRED_MODALITIES + self.modalities)
        if not frames:
            raise PanosuncgError(f"trajectory {key} of split {self.split!r} has no frames on disk "
                                 f"(dataset.json lists {n})", self.root / scene / traj)
        missing = sorted(set(range(n)) - set(frames))
        if missing:
            raise PanosuncgError(f"frame {missing[0]:06d} missing from trajectory {key} (dataset.json lists {n} frames)",
                                 frame_path(self.root, scene, traj, "rgb", missing[0]))
        if len(frames) != n:
            raise PanosuncgError(f"manifest mismatch: {len(frames)} frames on disk, dataset.json lists {n}",
                                 self.root / scene / traj)
        poses = {}
        for name in ("poses.txt", "poses_noisy.txt"):
            path = self.root / scene / traj / name
            _, poses[name] = read_tum(path)
            if len(poses[name]) != n:
                raise PanosuncgError(f"manifest mismatch: {len(poses[name])} poses, dataset.json lists {n} frames", path)
        return _Trajectory(scene, traj, info["height"], info["width"], poses["poses.txt"], poses["poses_noisy.txt"])

    def __len__(self) -> int:
        return len(self._samples)

    @property
    def samples(self) -> list[tuple[str, str, int]]:
        """``(scene, traj, target frame)`` of every item, in item order."""
        return [(self._trajs[ti].scene, self._trajs[ti].traj, t) for ti, t in self._samples]

    def _decode(self, tr: _Trajectory, modality: str, index: int) -> Tensor:
        """One frame file -> float32 [C, H, W] at native resolution, validated."""
        path = frame_path(self.root, tr.scene, tr.traj, modality, index)
        if modality == "rgb":
            a = read_png(path)
            shape, ok = (tr.height, tr.width, 3), a.dtype == np.uint8
        elif modality == "depth":
            a = read_depth_exr(path)
            shape, ok = (tr.height, tr.width), bool(np.isfinite(a).all() and (a >= 0).all())
        elif modality == "normal":
            a = read_normal_exr(path)
            shape, ok = (tr.height, tr.width, 3), bool(np.isfinite(a).all())
        else:
            a = read_png(path)
            shape, ok = (tr.height, tr.width), a.dtype == np.uint16
        if a.shape != shape or not ok:
            raise PanosuncgError(f"expected a valid {modality} frame of shape {shape}, got {a.dtype} {a.shape}", path)
        t = torch.from_numpy(a.astype(np.float32) / 255 if modality == "rgb" else a.astype(np.float32))
        return t.permute(2, 0, 1).contiguous() if t.ndim == 3 else t[None]

    def _convert(self, x: Tensor, modality: str) -> Tensor:
        """Native [C, H, W] -> resized equirect [C, H', W'] or cube [6, C, w, w]."""
        x = x[None]
        if self.height is not None:
            x = resize_image(x, self.height) if modality == "rgb" else resize_nearest(x, self.height)
        if self.mode == "cube":
            x = equi_to_cube(x, mode="bilinear" if modality == "rgb" else "nearest")
        return x[0]

    def _frame(self, traj_index: int, modality: str, index: int) -> Tensor:
        """A decoded, resized (and converted) frame, float32; served from the cache if enabled."""
        tr = self._trajs[traj_index]
        key = (traj_index, modality, index)
        if self._memory is not None and key in self._memory:
            return self._memory[key].clone()
        cached = None
        if self._cache_dir is not None:
            rel = frame_path("", tr.scene, tr.traj, modality, index).as_posix()
            sha = self._sha.get(rel)
            if sha is None:
                raise PanosuncgError("manifest mismatch: file not listed in dataset.json", self.root / rel)
            cached = self._cache_dir / tr.scene / tr.traj / f"{modality}_{index:06d}_{sha[:16]}.npy"
            if cached.exists():
                return torch.from_numpy(np.load(cached))
        out = self._convert(self._decode(tr, modality, index), modality)
        if self._memory is not None:
            self._memory[key] = out
        if cached is not None:
            with atomic_path(cached) as tmp:
                np.save(tmp, out.numpy())
        return out

    def __getitem__(self, i: int) -> dict:
        ti, t = self._samples[i]
        tr = self._trajs[ti]
        frames = t + self._offsets
        depth = self._frame(ti, "depth", t)
        item = {
            "rgb": torch.stack([self._frame(ti, "rgb", int(f)) for f in frames]),
            "depth": depth,
            "valid": depth > 0,
            "pose_gt": torch.from_numpy((invert_pose_np(tr.poses[frames]) @ tr.poses[t]).astype(np.float32)),
            "pose_noisy": torch.from_numpy((invert_pose_np(tr.poses_noisy[frames]) @ tr.poses_noisy[t]).astype(np.float32)),
            "scene": tr.scene,
            "traj": tr.traj,
            "frames": torch.from_numpy(frames.astype(np.int64)),
        }
        for m in self.modalities:
            x = self._frame(ti, m, t)
            item[m] = x if m == "normal" else x.long()
        return item

    def __repr__(self) -> str:
        return (f"PanoSequenceDataset(root={str(self.root)!r}, split={self.split!r}, snippets={len(self)}, "
                f"trajectories={len(self._trajs)}, snippet={self.snippet}, stride={self.stride}, "
                f"height={self.height}, mode={self.mode!r}, modalities={self.modalities})")

