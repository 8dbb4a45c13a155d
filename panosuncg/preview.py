"""Pictures of a dataset: trajectory contact sheets, top-down maps and point clouds.

Plain data in, files out. Frames are read from the SPEC section 5 layout.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import atomic_path, read_depth_exr, read_json, read_normal_exr, read_png


def colorize_depth(depth: np.ndarray, vmax: float | None = None, cmap: str = "turbo") -> np.ndarray:
    """Range depth [H, W] metres -> uint8 [H, W, 3]; invalid (0) pixels are black."""
    import matplotlib

    valid = depth > 0
    vmax = float(np.percentile(depth[valid], 99)) if vmax is None and valid.any() else (vmax or 1.0)
    rgb = matplotlib.colormaps[cmap](np.clip(depth / vmax, 0, 1))[..., :3]
    rgb[~valid] = 0
    return (rgb * 255).astype(np.uint8)


def colorize_labels(labels: np.ndarray) -> np.ndarray:
    """Integer labels [H, W] -> uint8 [H, W, 3] with a fixed pseudo-random palette (0 is black)."""
    rng = np.random.default_rng(12345)
    palette = rng.integers(40, 256, size=(int(labels.max()) + 1, 3), dtype=np.uint8)
    palette[0] = 0
    return palette[labels]


def _frame_paths(root: Path, scene: str, traj: str) -> list[str]:
    rgb_dir = root / scene / traj / "rgb"
    if not rgb_dir.is_dir():
        raise PanosuncgError(f"no trajectory {scene}/{traj} (missing {rgb_dir.name}/)", root)
    return sorted(p.stem for p in rgb_dir.glob("*.png"))


def first_trajectory(root: str | os.PathLike, split: str | None = None) -> tuple[str, str]:
    """The first (scene, traj) of the dataset (of ``split`` when given), by name."""
    root = Path(root)
    manifest = read_json(root / "dataset.json")
    keys = sorted(manifest.get("trajectories", {}))
    if split is not None:
        scenes = set(manifest.get("splits", {}).get(split, []))
        keys = [k for k in keys if k.split("/")[0] in scenes]
    if not keys:
        raise PanosuncgError("dataset has no trajectories", root / "dataset.json")
    scene, traj = keys[0].split("/")
    return scene, traj


def contact_sheet(root: str | os.PathLike, scene: str, traj: str, out: str | os.PathLike, max_frames: int = 6) -> Path:
    """Write a PNG grid of a trajectory: one row per sampled frame, columns RGB, depth
    (turbo colormap with a metre scale bar), camera-frame normals and semantic classes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    root = Path(root)
    frames = _frame_paths(root, scene, traj)
    if not frames:
        raise PanosuncgError(f"trajectory {scene}/{traj} has no frames", root)
    pick = [frames[i] for i in np.unique(np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).round().astype(int))]
    base = root / scene / traj
    depths = [read_depth_exr(base / "depth" / f"{f}.exr") for f in pick]
    vmax = max(float(np.percentile(d[d > 0], 99)) if (d > 0).any() else 1.0 for d in depths)
    cols = ["rgb", "depth", "normal", "semantic"]
    h, w = depths[0].shape
    fig, axes = plt.subplots(len(pick), 4, figsize=(4 * 3.0, len(pick) * 1.6 + 1.2), squeeze=False, layout="constrained")
    for r, (f, d) in enumerate(zip(pick, depths, strict=True)):
        panels = [read_png(base / "rgb" / f"{f}.png"), None, None, None]
        normal_path, sem_path = base / "normal" / f"{f}.exr", base / "semantic" / f"{f}.png"
        panels[2] = ((read_normal_exr(normal_path) + 1) * 127.5).clip(0, 255).astype(np.uint8) if normal_path.exists() else np.zeros((h, w, 3), np.uint8)
        panels[3] = colorize_labels(read_png(sem_path).astype(np.int64)) if sem_path.exists() else np.zeros((h, w, 3), np.uint8)
        for c, ax in enumerate(axes[r]):
            if c == 1:
                im = ax.imshow(d, cmap="turbo", vmin=0, vmax=vmax, interpolation="nearest")
            else:
                ax.imshow(panels[c], interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(cols[c])
            if c == 0:
                ax.set_ylabel(f"frame {f}", fontsize=8)
    fig.colorbar(im, ax=axes[:, 1].tolist(), orientation="horizontal", fraction=0.04, pad=0.02, label="range depth (m)")
    fig.suptitle(f"{scene} / {traj}  ({len(frames)} frames, {h}x{w})")
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
    return out


def frame_rays(shape: tuple[int, int], path: str | os.PathLike | None = None) -> np.ndarray:
    """Unit camera-frame ray [H, W, 3] of every pixel of a frame file of ``shape``.

    An equirect is H x 2H (SPEC section 2); a cubemap render is a strip of six w x w faces,
    w x 6w, in the paper's face order (SPEC section 3). Any other shape is refused.
    """
    import torch

    from panosuncg.geometry.cubemap import face_rays
    from panosuncg.geometry.equirect import equirect_rays
    from panosuncg.render.renderer import faces_to_strip

    h, w = shape
    if w == 2 * h:
        return equirect_rays(h, dtype=torch.float64).numpy()
    if w == 6 * h:
        return faces_to_strip(face_rays(h, dtype=torch.float64).numpy())
    raise PanosuncgError(f"a {h} x {w} frame is neither an equirect (W = 2H) nor a cube-face strip (W = 6H)", path)


def frame_points(root: str | os.PathLike, scene: str, traj: str, frame: int, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """One frame's valid depth pixels as world points and colours.

    Equirect and cubemap-strip frames alike; with ``stride`` every n-th pixel of the full
    grid in each direction (rays and colours of exactly those pixels).

    Returns:
        ``(points [N, 3] float64 world metres, colours [N, 3] uint8)``.
    """
    from panosuncg.geometry import read_tum

    if stride < 1:
        raise PanosuncgError(f"stride must be at least 1, got {stride}")
    root = Path(root)
    base = root / scene / traj
    depth_path = base / "depth" / f"{frame:06d}.exr"
    full = read_depth_exr(depth_path)
    rgb = read_png(base / "rgb" / f"{frame:06d}.png")
    if rgb.shape[:2] != full.shape:
        raise PanosuncgError(f"rgb is {rgb.shape[0]} x {rgb.shape[1]} but depth is {full.shape[0]} x {full.shape[1]}",
                             base / "rgb" / f"{frame:06d}.png")
    rays = frame_rays(full.shape, depth_path)[::stride, ::stride]
    depth, rgb = full[::stride, ::stride], rgb[::stride, ::stride]
    _, T_wc = read_tum(base / "poses.txt")
    line = frame
    if (base / "render.json").is_file():  # ``render --frames``: poses.txt holds the rendered frames only
        frames = read_json(base / "render.json").get("frames")
        if isinstance(frames, list) and len(frames) == len(T_wc):
            if frame not in frames:
                raise PanosuncgError(f"frame {frame} was not rendered (render.json lists {len(frames)})", base)
            line = frames.index(frame)
    if line >= len(T_wc):
        raise PanosuncgError(f"frame {frame} beyond the {len(T_wc)} poses", base / "poses.txt")
    valid = depth > 0
    pts = rays[valid] * depth[valid, None].astype(np.float64)
    p = pts @ T_wc[line, :3, :3].T + T_wc[line, :3, 3]
    return p, rgb[valid][:, :3]


def export_pointcloud(root: str | os.PathLike, scene: str, traj: str, frames: list[int], out: str | os.PathLike, stride: int = 1) -> int:
    """Fuse the given frames into one coloured PLY point cloud in world coordinates.

    Returns:
        The number of points written.
    """
    import trimesh

    parts = [frame_points(root, scene, traj, f, stride) for f in frames]
    pts = np.concatenate([p for p, _ in parts])
    cols = np.concatenate([c for _, c in parts])
    cloud = trimesh.PointCloud(pts, colors=np.concatenate([cols, np.full((len(cols), 1), 255, np.uint8)], 1))
    with atomic_path(out) as tmp:
        cloud.export(tmp, file_type="ply")
    return len(pts)


def top_down_map(root: str | os.PathLike, scene: str, out: str | os.PathLike) -> bool:
    """Top-down map of a scene with all of its dataset trajectories drawn on it.

    Returns:
        False when the scene's files are not in the dataset (nothing written).
    """
    from panosuncg.scenes import load_scene
    from panosuncg.trajectories import load_trajectory, plot_trajectories

    root = Path(root)
    scene_dir = root / "scenes" / scene
    if not (scene_dir / "scene.json").exists():
        return False
    dirs = sorted(p.parent for p in (root / scene).glob("traj_*/poses.txt"))
    plot_trajectories(load_scene(scene_dir).mesh(), [load_trajectory(d) for d in dirs], out, labels=[d.name for d in dirs])
    return True
