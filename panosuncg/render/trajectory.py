"""Render the frames of one trajectory (``panosuncg render``) and the reusable pieces the
dataset builder calls per frame chunk.

The Mitsuba scene is loaded once per (scene, settings) and process (:func:`get_renderer`
keeps the last one), so consecutive chunks of a trajectory on a worker reuse the loaded
scene and its compiled kernels.
"""

from __future__ import annotations

import gc
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import sha256_file
from panosuncg.render.renderer import (
    FrameRenderer,
    RenderSettings,
    TracedFrame,
    frame_paths,
    frame_seed,
    write_frame,
)


def scene_for_render(scene_dir: str | os.PathLike) -> tuple[dict, dict[str, tuple[int, int]]]:
    """Mitsuba scene dict and shape labels of a saved scene folder (scene.json + scene.glb).

    Returns:
        ``(scene_dict, {shape id: (semantic, instance)})``; labels come from the shape
        keys ``obj{instance:05d}_{semantic:03d}_{k}`` written by ``panosuncg.scenes``.
    """
    from panosuncg import scenes

    scene = scenes.load_scene(scene_dir)
    d = scenes.to_mitsuba(scene)
    return d, scenes.shape_labels(d)


_CACHE: dict[tuple, FrameRenderer] = {}


def get_renderer(scene_dir: str | os.PathLike, settings: RenderSettings, threads: int | None = None) -> FrameRenderer:
    """The :class:`FrameRenderer` of ``scene_dir`` with ``settings``, loaded once per process."""
    key = (str(Path(scene_dir).resolve()), settings, threads)
    if key not in _CACHE:
        _CACHE.clear()  # one scene at a time bounds a worker's memory...
        gc.collect()  # ...once the old scene's reference cycles are collected
        d, labels = scene_for_render(scene_dir)
        _CACHE[key] = FrameRenderer(d, labels, settings, threads=threads)
    return _CACHE[key]


def trajectory_seed(traj_dir: str | os.PathLike) -> int:
    """The ``seed`` of ``trajectory.json`` in ``traj_dir`` (0 if absent)."""
    from panosuncg.fileio import read_json

    p = Path(traj_dir) / "trajectory.json"
    if not p.exists():
        return 0
    seed = read_json(p).get("seed", 0)
    if not isinstance(seed, int):
        raise PanosuncgError(f"'seed' must be an integer, got {seed!r}", p)
    return seed


def frames_done(out_dir: Path, index: int, modalities: Iterable[str]) -> bool:
    """True when every file of frame ``index`` exists (files appear only when complete)."""
    return all((out_dir / rel).exists() for rel in frame_paths(index, modalities).values())


def render_frames(
    renderer: FrameRenderer,
    poses: np.ndarray,
    out_dir: str | os.PathLike,
    indices: Iterable[int],
    base_seed: int,
    skip_existing: bool = True,
    on_frame: Callable[[int], None] | None = None,
) -> dict[str, str]:
    """Render and write frames ``indices`` of a trajectory.

    Three stages overlap, one thread each: this thread runs a frame's Dr.Jit kernels
    (:meth:`FrameRenderer.trace`) while the previous frame is denoised (OIDN) and the one
    before it is encoded, written and hashed. Interleaving OIDN with path tracing keeps both
    cores busy through each one's serial stretches (``docs/design/rendering.md``, "Denoising
    on its own thread"). At most three frames are in flight, so memory stays
    bounded. If a frame fails, the frames traced before it are still finished and written.

    Args:
        poses: [N, 4, 4] T_wc of the whole trajectory.
        out_dir: trajectory folder; files go to ``<modality>/<index:06d>.<ext>``.
        base_seed: trajectory seed; frame i uses :func:`frame_seed` (base_seed, i).
        skip_existing: keep frames whose files all exist (resume).
        on_frame: called with each finished frame index, in order.
    Returns:
        ``{path relative to out_dir: sha256}`` of every file of these frames.
    """
    from concurrent.futures import Future, ThreadPoolExecutor

    out_dir = Path(out_dir)
    mods = list(renderer.settings.modalities) + (["rgb_linear"] if renderer.settings.rgb_exr and "rgb" in renderer.settings.modalities else [])
    cube = renderer.settings.camera == "cubemap"
    hashes: dict[str, str] = {}

    def write(i: int, frame: dict | None) -> int:
        if frame is not None:
            write_frame(out_dir, i, frame, cubemap=cube)
        for rel in frame_paths(i, mods).values():
            hashes[rel] = sha256_file(out_dir / rel)
        return i

    with ThreadPoolExecutor(1, thread_name_prefix="panosuncg-denoise") as denoiser, \
            ThreadPoolExecutor(1, thread_name_prefix="panosuncg-writer") as writer:
        denoising: tuple[int, TracedFrame | None, Future | None] | None = None  # (index, traced, its OIDN)
        writing: Future | None = None

        def hand_on() -> None:
            """Finish the denoised frame (on this thread: Dr.Jit) and queue it for writing."""
            nonlocal denoising, writing
            if denoising is None:
                return
            (i, traced, linear), denoising = denoising, None
            frame = None if traced is None else renderer.finish(traced, linear.result())
            finished()
            writing = writer.submit(write, i, frame)

        def finished() -> None:
            """Wait for the frame being written and report it."""
            nonlocal writing
            done, writing = writing, None
            if done is not None:
                i = done.result()
                if on_frame is not None:
                    on_frame(i)

        try:
            for i in indices:
                traced = None
                if not (skip_existing and frames_done(out_dir, i, mods)):
                    traced = renderer.trace(poses[i], frame_seed(base_seed, i))
                hand_on()
                denoising = (i, traced, None if traced is None else denoiser.submit(renderer.denoise, traced))
        finally:  # also after an error: the frames traced so far are written before it propagates
            try:
                hand_on()
            finally:
                finished()
    return hashes


def render_trajectory(
    scene_dir: str | os.PathLike,
    traj_dir: str | os.PathLike,
    out_dir: str | os.PathLike,
    settings: RenderSettings | None = None,
    seed: int | None = None,
    on_frame: Callable[[int], None] | None = None,
) -> dict[str, str]:
    """Render every pose of ``TRAJ_DIR/poses.txt`` in the scene at ``scene_dir``.

    Args:
        settings: passes and quality (default :class:`RenderSettings`).
        seed: sampler base seed (default: ``trajectory.json``'s seed, else 0).
    Returns:
        ``{path relative to out_dir: sha256}`` of the written frame files.
    """
    from panosuncg.geometry.poses import read_tum

    _, poses = read_tum(Path(traj_dir) / "poses.txt")
    base = trajectory_seed(traj_dir) if seed is None else seed
    renderer = get_renderer(scene_dir, settings or RenderSettings())
    return render_frames(renderer, poses, out_dir, range(len(poses)), base, skip_existing=False, on_frame=on_frame)
