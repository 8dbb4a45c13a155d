"""Tiny datasets in the SPEC section 5 layout, rendered with Mitsuba, for the data tests.

:func:`write_tiny_dataset` renders box rooms whose walls, floor, ceiling and boxes
carry random-colour block textures (so photometric warps are informative) through
the renderer's equirect sensor (:class:`panosuncg.render.renderer.FrameRenderer`):
path-traced RGB with OIDN, and one ray per pixel centre for depth, normals and labels.
The manifest follows :mod:`panosuncg.dataset.manifest` (schema 1).

:func:`shared_tiny_dataset` builds it once per test run, shared by the pytest-xdist
workers through a file lock. Tests must not modify it: copy it first (:func:`copy_dataset`).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import trimesh

from panosuncg.fileio import sha256_file, write_json, write_text
from panosuncg.geometry import level_camera_rotation, make_pose, write_tum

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
ROOM = (6.0, 4.0, 2.8)
FPS = 10.0
# scene id, split, number of trajectories
SCENES = (("scene_00000", "train", 2), ("scene_00001", "val", 1), ("scene_00002", "test", 1))


def _block_texture(rng: np.random.Generator, blocks: int = 12, px: int = 8) -> np.ndarray:
    """Random-colour square blocks, float32 [blocks*px, blocks*px, 3] reflectance."""
    b = rng.uniform(0.1, 0.9, (blocks, blocks, 3)).astype(np.float32)
    return np.repeat(np.repeat(b, px, 0), px, 1)


def _rectangle(mi, c0, c1, c3):
    """to_world of Mitsuba's rectangle ([-1, 1]^2, normal +z) onto the parallelogram c0, c1, c3."""
    c0, c1, c3 = (np.asarray(c, float) for c in (c0, c1, c3))
    a, b = (c1 - c0) / 2, (c3 - c0) / 2
    n = np.cross(a, b)
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = a, b, n / np.linalg.norm(n), c0 + a + b
    return mi.ScalarTransform4f(M.tolist())


def _scene(mi, seed: int) -> tuple[dict, dict[str, tuple[int, int]], trimesh.Scene]:
    """A textured box room: (Mitsuba scene dict, shape labels, glTF-ready trimesh scene)."""
    rng = np.random.default_rng(seed)
    sx, sy, sz = ROOM

    def bsdf():
        return {"type": "diffuse", "reflectance": {"type": "bitmap", "bitmap": mi.Bitmap(_block_texture(rng)), "raw": True}}

    d: dict = {"type": "scene"}
    labels: dict[str, tuple[int, int]] = {}
    surfaces = [  # (key, semantic, corners c0, c1, c3 with the normal facing into the room)
        ("obj00001_002_0", 2, (0, 0, 0), (sx, 0, 0), (0, sy, 0)),
        ("obj00002_003_0", 3, (0, 0, sz), (0, sy, sz), (sx, 0, sz)),
        ("obj00003_001_0", 1, (0, 0, 0), (0, 0, sz), (sx, 0, 0)),
        ("obj00003_001_1", 1, (sx, 0, 0), (sx, 0, sz), (sx, sy, 0)),
        ("obj00003_001_2", 1, (sx, sy, 0), (sx, sy, sz), (0, sy, 0)),
        ("obj00003_001_3", 1, (0, sy, 0), (0, sy, sz), (0, 0, 0)),
    ]
    meshes = []
    for key, sem, c0, c1, c3 in surfaces:
        d[key] = {"type": "rectangle", "to_world": _rectangle(mi, c0, c1, c3), "bsdf": bsdf()}
        labels[key] = (sem, int(key[3:8]))
        c0, c1, c3 = (np.asarray(c, float) for c in (c0, c1, c3))
        meshes.append(trimesh.Trimesh([c0, c1, c1 + c3 - c0, c3], [[0, 1, 2], [0, 2, 3]]))
    for i in range(3):  # boxes along the long walls, clear of the camera paths (y ~ 2)
        ext = rng.uniform([0.4, 0.4, 0.4], [1.0, 0.7, 1.6])
        y = ext[1] / 2 + 0.05 if i % 2 == 0 else sy - ext[1] / 2 - 0.05
        centre = np.array([1.0 + 2.0 * i + rng.uniform(-0.3, 0.3), y, ext[2] / 2])
        key = f"obj{10 + i:05d}_024_0"
        d[key] = {"type": "cube", "to_world": mi.ScalarTransform4f().translate(centre.tolist()).scale((ext / 2).tolist()), "bsdf": bsdf()}
        labels[key] = (24, 10 + i)
        meshes.append(trimesh.creation.box(extents=ext, transform=trimesh.transformations.translation_matrix(centre)))
    key = "obj00020_006_0"
    lamp = [(sx / 2 - 0.3, sy / 2 - 0.3, sz - 0.01), (sx / 2 - 0.3, sy / 2 + 0.3, sz - 0.01), (sx / 2 + 0.3, sy / 2 - 0.3, sz - 0.01)]
    d[key] = {"type": "rectangle", "to_world": _rectangle(mi, *lamp),
              "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [14.0, 13.0, 12.0]}}}
    labels[key] = (6, 20)
    glb = trimesh.Scene(meshes)
    glb.apply_transform(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], float))  # z-up -> glTF y-up
    return d, labels, glb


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
    """Render a complete tiny dataset (3 scenes, 4 trajectories) into ``root``.

    ``camera="cubemap"`` writes the renderer's 6-face strips (``height/2 x 3*height``).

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
        scene_dict, labels, glb = _scene(mi, seed=s)
        write_json(root / "scenes" / scene / "scene.json", {"generator": "tests.data_fixtures", "version": FIXTURE_VERSION, "seed": s, "room": ROOM})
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


def copy_dataset(src: Path, dst: Path) -> Path:
    """A writable copy of a fixture dataset."""
    shutil.copytree(src, dst)
    return dst


def shared_tiny_dataset(tmp_path_factory, worker_id: str) -> Path:
    """Build the tiny dataset once per test run (64 x 128, 4 trajectories of 6 frames).

    Wrap it in each test module as a session fixture::

        @pytest.fixture(scope="session")
        def tiny_dataset(tmp_path_factory, worker_id):
            return shared_tiny_dataset(tmp_path_factory, worker_id)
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
