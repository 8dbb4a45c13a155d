"""Synthetic ground truth and submissions in the SPEC layouts, for tests and benchmarks.

Needs only the base (scoring) install: numpy and OpenEXR, no torch, Mitsuba or trimesh.
:func:`write_gt_dataset` writes ground truth, :func:`write_submission` a submission made
from it (SPEC section 6). The depth is a smooth, seeded, per-frame-varying range field with a few invalid
pixels (0, and beyond 10 m); poses are a smooth seeded walk with yaw turns. Not a
render: only the files the scorer reads (``dataset.json``, ``depth/*.exr``,
``poses.txt``) are written.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from panosuncg.fileio import sha256_file, write_depth_exr, write_json


def synthetic_depth(height: int, width: int, frame: int, seed: int) -> np.ndarray:
    """Range [H, W] float32 in about (0.5, 12) m with ~1% zeros; deterministic in (frame, seed)."""
    rng = np.random.default_rng([seed, frame])
    v = (np.arange(height, dtype=np.float32)[:, None] + 0.5) / height
    u = (np.arange(width, dtype=np.float32)[None, :] + 0.5) / width
    a, b, c = rng.uniform(0.5, 1.5, 3).astype(np.float32)
    d = 3.0 + a * np.sin(2 * np.pi * (u + 0.1 * frame)) + b * np.cos(np.pi * v * 3) + c * u * v
    d = (d * (1.0 + 0.02 * rng.standard_normal((height, width)))).astype(np.float32)
    d[rng.random((height, width)) < 0.01] = 0.0
    d[0, : max(1, width // 16)] = 12.0  # beyond the default max_depth
    return d


def synthetic_poses(frames: int, seed: int) -> np.ndarray:
    """Camera-to-world poses [N, 4, 4]: a smooth walk of ~5 cm steps turning about world z."""
    from panosuncg.geometry import level_camera_rotation, make_pose

    rng = np.random.default_rng(seed)
    yaw = np.cumsum(rng.normal(0.0, 0.05, frames))
    step = 0.05 * np.stack([np.cos(yaw), np.sin(yaw), 0.01 * rng.standard_normal(frames)], -1)
    return make_pose(level_camera_rotation(yaw), np.cumsum(step, 0) + [0.0, 0.0, 1.5])


def write_gt_dataset(
    root: str | os.PathLike,
    *,
    splits: dict[str, int] | None = None,
    trajectories: int = 2,
    frames: int = 3,
    height: int = 16,
    seed: int = 0,
    hash_files: bool = True,
    workers: int = 1,
) -> dict:
    """Write ``dataset.json`` + ``<scene>/<traj>/{depth/*.exr, poses.txt}``; returns the manifest.

    Args:
        splits: scenes per split, default ``{"train": 1, "val": 0, "test": 2}``; scene
            ids are numbered across splits in train, val, test order.
        trajectories, frames: per scene and per trajectory. height: H; equirect W = 2H.
        seed: base seed (depth from :func:`synthetic_depth`, poses from :func:`synthetic_poses`).
        hash_files: list the sha256 of every file in the manifest. workers: writer threads.
    """
    from panosuncg.geometry import write_tum

    root = Path(root)
    splits = {"train": 1, "val": 0, "test": 2} if splits is None else splits
    names, table, jobs = {}, {}, []
    n = 0
    for split in ("train", "val", "test"):
        names[split] = [f"scene_{n + i:05d}" for i in range(splits.get(split, 0))]
        n += splits.get(split, 0)
        for scene in names[split]:
            for t in range(trajectories):
                key = f"{scene}/traj_{t:02d}"
                s = seed * 100003 + int(scene[6:]) * 101 + t
                table[key] = {"frames": frames, "height": height, "width": 2 * height, "camera": "equirect"}
                write_tum(root / key / "poses.txt", np.arange(frames) / 10.0, synthetic_poses(frames, s))
                jobs += [(key, i, s) for i in range(frames)]

    def one(job):
        key, i, s = job
        write_depth_exr(root / key / "depth" / f"{i:06d}.exr", synthetic_depth(height, 2 * height, i, s))

    with ThreadPoolExecutor(workers) as ex:
        list(ex.map(one, jobs))
    files = {}
    if hash_files:
        files = {p.relative_to(root).as_posix(): sha256_file(p) for p in sorted(root.rglob("*")) if p.is_file()}
    manifest = {"schema": 1, "splits": names, "trajectories": table, "files": files}
    write_json(root / "dataset.json", manifest)
    return manifest


def write_submission(
    gt_root: str | os.PathLike,
    out: str | os.PathLike,
    *,
    split: str = "test",
    method: str = "synthetic",
    depth_scale: str = "relative",
    depth: Callable[[np.ndarray, str, int], np.ndarray] | None = None,
    poses: Callable[[np.ndarray, str], np.ndarray] | None = None,
    with_depth: bool = True,
    with_poses: bool = True,
    workers: int = 1,
) -> Path:
    """Write a submission directory (SPEC section 6) from the ground truth, transformed.

    Args:
        gt_root: a dataset root (e.g. :func:`write_gt_dataset`'s); ``split`` selects its
            trajectories. out: the submission directory. method, depth_scale: ``meta.json``.
        depth: ``f(gt [H, W], key, index) -> array`` saved as ``.npy``; the default is
            the ground truth with its invalid pixels set to 1 m (a perfect prediction).
        poses: ``f(T_wc [N, 4, 4], key) -> T_wc`` written as ``poses.txt``; default identity.
        with_depth, with_poses: write that part. workers: writer threads.
    Returns:
        ``out`` as a Path.
    """
    from panosuncg.geometry import write_tum
    from panosuncg.scoring.gt import load_ground_truth

    gt = load_ground_truth(gt_root, split)
    out = Path(out)
    write_json(out / "meta.json", {"method": method, "depth_scale": depth_scale})

    def default_depth(g: np.ndarray, key: str, i: int) -> np.ndarray:
        return np.where(g > 0, g, np.float32(1.0)).astype(np.float32)

    f = depth or default_depth

    def one(job):
        key, i = job
        path = out / key / "depth" / f"{i:06d}.npy"
        path.parent.mkdir(parents=True, exist_ok=True)
        np.save(path, f(gt.read_depth(key, i), key, i))

    if with_depth:
        with ThreadPoolExecutor(workers) as ex:
            list(ex.map(one, [(k, i) for k, t in gt.trajectories.items() for i in range(t.frames)]))
    if with_poses:
        for key, t in gt.trajectories.items():
            T = gt.read_poses(key)
            write_tum(out / key / "poses.txt", np.arange(t.frames) / 10.0, poses(T, key) if poses else T)
    return out
