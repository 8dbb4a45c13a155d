"""Small datasets in the SPEC section 5 layout, for tests, benchmarks and demos.

- :func:`write_tiny_dataset`: rendered with Mitsuba (:class:`panosuncg.render.renderer.FrameRenderer`,
  equirect or cubemap): three :func:`~panosuncg.testing.rooms.textured_box_room` scenes, four
  trajectories of short straight walks with a slow turn, path-traced RGB with OIDN and one
  ray per pixel centre for depth, normals and labels; schema-1 manifest
  (:mod:`panosuncg.dataset.manifest`). :func:`shared_tiny_dataset` builds it once per test
  run, shared by the pytest-xdist workers through a file lock; tests must not modify it (copy
  it first: :func:`copy_dataset`; after a deliberate edit, :func:`rehash`).
- :func:`write_room_dataset`: the analytic rooms of :mod:`panosuncg.models.synthetic` (exact
  range depth, procedural RGB, no Mitsuba), with RGB, depth, poses and noisy poses.

The ground truth and submissions of the scorer (depth and poses only) are in
:mod:`panosuncg.testing.submissions`.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from panosuncg.fileio import sha256_file, write_json, write_text
from panosuncg.geometry import level_camera_rotation, make_pose, write_tum
from panosuncg.testing.rooms import ROOM, textured_box_room

FIXTURE_VERSION = 2
CLASSES = [
    {"id": 0, "name": "unknown"},
    {"id": 1, "name": "wall"},
    {"id": 2, "name": "floor"},
    {"id": 3, "name": "ceiling"},
    {"id": 6, "name": "light"},
    {"id": 24, "name": "box"},
]
MODALITIES = ["rgb", "depth", "normal", "semantic", "instance"]
FPS = 10.0
# scene id, split, number of trajectories
SCENES = (("scene_00000", "train", 2), ("scene_00001", "val", 1), ("scene_00002", "test", 1))


def _poses(seed: int, frames: int) -> np.ndarray:
    """A short line through the room centre with a slow turn: T_wc [N, 4, 4]."""
    rng = np.random.default_rng(seed)
    start = np.array([rng.uniform(1.8, 2.6), rng.uniform(1.8, 2.2), rng.uniform(1.3, 1.6)])
    heading = rng.uniform(-0.3, 0.3)
    step = 0.1 * np.array([np.cos(heading), np.sin(heading), 0.0])  # 1 m/s at 10 fps
    yaw = heading + np.deg2rad(4.0) * np.arange(frames)
    return make_pose(level_camera_rotation(yaw), start + np.arange(frames)[:, None] * step)


def _noisy(T_wc: np.ndarray, seed: int) -> np.ndarray:
    """A deterministic drift standing in for the IMU model: growing yaw and position errors."""
    from scipy.spatial.transform import Rotation

    n = len(T_wc)
    t = np.arange(n) / FPS
    sign = np.random.default_rng(seed).choice([-1.0, 1.0], 2)
    out = T_wc.copy()
    out[:, :3, :3] = Rotation.from_rotvec(np.outer(sign[0] * 8.1e-3 * t, [0, 0, 1])).as_matrix() @ T_wc[:, :3, :3]
    out[:, :3, 3] += np.outer(sign[1] * 0.5 * 0.147 * t**2, [1, 0, 0])
    return out


def write_tiny_dataset(root: str | os.PathLike, height: int = 64, frames: int = 6, spp: int = 8,
                       camera: str = "equirect") -> Path:
    """Render a complete tiny dataset (3 scenes: train, val, test; 4 trajectories) into ``root``.

    Args:
        height: equirect height H in pixels (frames 2H x H); ``camera="cubemap"`` writes the
            renderer's 6-face strips (``H/2 x 3H``).
        frames: frames per trajectory (10 fps, 0.1 m apart). spp: RGB samples per pixel.
    Returns:
        ``root`` as a Path, holding dataset.json, splits/, scenes/ and the frames.
    """
    from panosuncg._mitsuba import mitsuba
    from panosuncg.render.renderer import FrameRenderer, RenderSettings, frame_seed, write_frame

    mi = mitsuba()
    root = Path(root)
    settings = RenderSettings(height=height, camera=camera, spp=spp, max_depth=3, denoise=True)
    fh, fw = settings.film_size
    splits: dict[str, list[str]] = {"train": [], "val": [], "test": []}
    scenes, trajectories = {}, {}
    for s, (scene, split, ntraj) in enumerate(SCENES):
        splits[split].append(scene)
        scene_dict, labels, glb = textured_box_room(mi, seed=s)
        write_json(root / "scenes" / scene / "scene.json", {"generator": "panosuncg.testing", "version": FIXTURE_VERSION, "seed": s, "room": ROOM})
        (root / "scenes" / scene / "scene.glb").write_bytes(glb.export(file_type="glb"))
        renderer = FrameRenderer(scene_dict, labels, settings)
        names = [f"traj_{k:02d}" for k in range(ntraj)]
        scenes[scene] = {"seed": s, "split": split, "trajectories": names}
        for k, traj in enumerate(names):
            tseed = 100 * s + k
            tdir = root / scene / traj
            T_wc = _poses(tseed, frames)
            stamps = np.arange(frames) / FPS
            write_tum(tdir / "poses.txt", stamps, T_wc)
            write_tum(tdir / "poses_noisy.txt", stamps, _noisy(T_wc, tseed))
            write_json(tdir / "trajectory.json", {"fps": FPS, "speed": 1.0, "seed": tseed, "frames": frames, "noise_model": {"type": "fixture_drift"}})
            for i, T in enumerate(T_wc):
                write_frame(tdir, i, renderer.render(T, frame_seed(tseed, i)), cubemap=camera == "cubemap")
            trajectories[f"{scene}/{traj}"] = {"frames": frames, "height": fh, "width": fw, "camera": camera}
    for split, ids in splits.items():
        write_text(root / "splits" / f"{split}.txt", "".join(f"{i}\n" for i in ids))
    write_manifest(root, {
        "schema": 1,
        "generator": {"name": "panosuncg", "version": "fixture"},
        "config": {"name": "fixture", "render": {"height": height, "spp": spp}},
        "resolved": {"scene": {"room": ROOM}, "trajectory": {"fps": FPS, "frames": frames}},
        "classes": CLASSES,
        "splits": splits,
        "scenes": scenes,
        "trajectories": trajectories,
        "modalities": MODALITIES,
    })
    return root


def write_manifest(root: str | os.PathLike, manifest: dict) -> None:
    """(Re)write dataset.json with ``files`` = the sha256 of every other file under ``root``."""
    root = Path(root)
    files = {p.relative_to(root).as_posix(): sha256_file(p) for p in sorted(root.rglob("*"))
             if p.is_file() and p.name != "dataset.json"}
    write_json(root / "dataset.json", {**manifest, "files": files})


def rehash(root: str | os.PathLike) -> None:
    """Refresh ``files`` in dataset.json after a deliberate edit (so only deeper checks can notice)."""
    import json

    root = Path(root)
    manifest = json.loads((root / "dataset.json").read_text())
    manifest.pop("files")
    write_manifest(root, manifest)


def copy_dataset(src: str | os.PathLike, dst: str | os.PathLike) -> Path:
    """A writable copy of a fixture dataset at ``dst`` (which must not exist); returns it."""
    shutil.copytree(src, dst)
    return Path(dst)


def shared_tiny_dataset(tmp_path_factory, worker_id: str) -> Path:
    """Build the tiny dataset once per test run (64 x 128, 4 trajectories of 6 frames).

    ``tests/conftest.py`` wraps it as the session fixture ``tiny_dataset``; ``worker_id`` is
    pytest-xdist's (``"master"`` without it). Returns the read-only dataset root.
    """
    from filelock import FileLock

    name = f"panosuncg_tiny_dataset_v{FIXTURE_VERSION}"
    base = tmp_path_factory.getbasetemp()
    if worker_id != "master":  # xdist: the run's directory, shared by all workers
        base = base.parent
    path = base / name
    with FileLock(str(path) + ".lock"):
        if not (path / "dataset.json").exists():
            tmp = base / f".{name}.partial"
            shutil.rmtree(tmp, ignore_errors=True)
            write_tiny_dataset(tmp)
            os.replace(tmp, path)
    return path


def write_room_dataset(root: str | os.PathLike, n_scenes: dict[str, int] | None = None, frames: int = 8, height: int = 32, seed: int = 0, fps: float = 5.0) -> Path:
    """Write analytic box rooms (:class:`panosuncg.models.synthetic.Room`) as a built dataset.

    SPEC section 5 layout with rgb (uint8 PNG), depth (float32 range EXR, metres),
    ``poses.txt``, ``poses_noisy.txt`` (SPEC section 7 noise) and a schema-1 manifest; one
    trajectory ``traj_00`` per room, equirect frames 2H x H.

    Args:
        n_scenes: rooms per split, default ``{"train": 2, "val": 1, "test": 1}``.
        frames: frames per trajectory. height: H in pixels. seed: base seed. fps: stamp rate.
    Returns:
        The dataset root, readable by :class:`panosuncg.dataset.PanoSequenceDataset` and the scorer.
    """
    from panosuncg.dataset.manifest import make_manifest
    from panosuncg.fileio import write_depth_exr, write_png
    from panosuncg.models.synthetic import SPLITS, SyntheticRoomDataset, render_frame
    from panosuncg.trajectories.noise import noise_model, noise_seed, noisy_poses

    root = Path(root)
    n_scenes = n_scenes or {"train": 2, "val": 1, "test": 1}
    splits: dict[str, list[str]] = {}
    scenes: dict[str, dict] = {}
    trajs: dict[str, dict] = {}
    for split in SPLITS:
        ds = SyntheticRoomDataset(n_scenes.get(split, 0), frames, 1, height, "equirect", seed, split)
        splits[split] = ds.scenes
        for scene, room in zip(ds.scenes, ds.rooms, strict=True):
            tdir = root / scene / "traj_00"
            for f in range(frames):
                rgb, depth = render_frame(room, f, "equi", height)
                write_png(tdir / "rgb" / f"{f:06d}.png", np.round(rgb.permute(1, 2, 0).numpy() * 255).astype(np.uint8))
                write_depth_exr(tdir / "depth" / f"{f:06d}.exr", depth[0].numpy())
            stamps = np.arange(frames) / fps
            write_tum(tdir / "poses.txt", stamps, room.T_wc)
            nseed = noise_seed(seed, len(trajs))
            write_tum(tdir / "poses_noisy.txt", stamps, noisy_poses(room.T_wc, stamps, nseed))  # SPEC section 7
            write_json(tdir / "trajectory.json", {"fps": fps, "source": "panosuncg.testing", "noise_model": noise_model(nseed, 1.0)})
            scenes[scene] = {"seed": seed, "split": split, "trajectories": ["traj_00"]}
            trajs[f"{scene}/traj_00"] = {"frames": frames, "height": height, "width": 2 * height, "camera": "equirect"}
        (root / "splits").mkdir(parents=True, exist_ok=True)
        (root / "splits" / f"{split}.txt").write_text("".join(s + "\n" for s in ds.scenes))
    files = {p.relative_to(root).as_posix(): sha256_file(p) for p in sorted(root.rglob("*")) if p.is_file() and p.name != "dataset.json"}
    config = {"generator": "panosuncg.testing", "frames": frames, "height": height, "seed": seed}
    manifest = make_manifest(config, {}, [{"id": 0, "name": "unknown"}], splits, scenes, trajs, ["rgb", "depth"], files)
    write_json(root / "dataset.json", manifest)
    return root
