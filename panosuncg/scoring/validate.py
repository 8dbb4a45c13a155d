"""Strict structural validation of a submission against the ground truth (SPEC section 6).

Checks everything that does not need the pixels, and collects every problem found
(up to a limit) rather than stopping at the first: ``meta.json``; every path
(unknown scene, scene from another split, unknown trajectory, unexpected file, a
frame given twice, extra frames, missing frames); every depth file's header (shape
[H, W] or cubemap [6, H/2, H/2], dtype float32, ``.npy`` size consistent with its
header, never pickle); every ``poses.txt`` (TUM syntax, one pose per frame,
strictly increasing timestamps). Pixel values (NaN, inf, <= 0, and an EXR's
pixel type) are checked when each frame is read (see :mod:`panosuncg.scoring.scoring`).

Frames are paired with the ground truth by file name only (``NNNNNN`` = frame
index), predicted poses by line order (line i = frame i).
"""

from __future__ import annotations

import re
import tempfile
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.scoring.gt import GroundTruth
from panosuncg.scoring.problems import Problems
from panosuncg.scoring.submission import (
    META,
    OTHER_MAX_BYTES,
    Meta,
    Source,
    frame_max_bytes,
    printable,
    read_header,
    read_meta,
)

FRAME_RE = re.compile(r"([0-9]{6})\.(npy|exr)")  # ASCII digits, matched against the whole name
DTYPE = np.dtype(np.float32)
MAX_TRANSLATION = 1e6
"""Largest accepted camera position coordinate in a predicted ``poses.txt`` (metres)."""
IGNORED_LISTED = 20
"""How many ignored top-level files the report names."""


def poses_max_bytes(frames: int) -> int:
    """Largest accepted ``poses.txt`` for a trajectory of ``frames`` frames: 256 bytes a
    pose plus 64 KiB of comments."""
    return (64 << 10) + 256 * frames


@dataclass(frozen=True)
class FrameFile:
    """A predicted depth map: trajectory key, frame index, relative path, ``"equi"``/``"cube"``."""

    key: str
    index: int
    rel: str
    layout: str


@dataclass
class Plan:
    """What a valid submission holds, ready to score."""

    meta: Meta | None
    frames: list[FrameFile] = field(default_factory=list)
    poses: dict[str, np.ndarray] = field(default_factory=dict)  # key -> predicted T_wc [N, 4, 4]
    ignored: list[str] = field(default_factory=list)  # top-level files other than meta.json


def _list(items, n: int = 5) -> str:
    items = list(items)
    shown = ", ".join(items[:n])
    return shown + (f", ... ({len(items) - n} more)" if len(items) > n else "")


def expected_shapes(height: int, width: int) -> tuple[tuple[int, ...], ...]:
    """Accepted depth array shapes for a ground truth of [height, width]."""
    shapes: tuple[tuple[int, ...], ...] = ((height, width),)
    if width == 2 * height and height % 2 == 0:
        shapes += ((6, height // 2, height // 2),)
    return shapes


def check_dtype(dtype: np.dtype) -> str | None:
    """Why a depth dtype is refused (SPEC: float32, either byte order), or None."""
    if dtype.kind == "f" and dtype.itemsize == 4 and dtype.fields is None:
        return None
    hint = " (convert with .astype(numpy.float32))" if dtype.kind in "fiu" else ""
    return f"dtype {dtype}, expected float32{hint}"


def read_tum_source(src: Source, rel: str, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """``read_tum`` for a file of a directory or zip submission, read once and capped at
    :func:`poses_max_bytes`; positions beyond :data:`MAX_TRANSLATION` are refused. Errors
    name the submission path."""
    from panosuncg.geometry import read_tum

    try:
        data = src.read_bytes(rel, poses_max_bytes(frames))
        with tempfile.TemporaryDirectory(prefix="panosuncg-poses-") as tmp:
            path = Path(tmp) / "poses.txt"
            path.write_bytes(data)
            stamps, T = read_tum(path)
    except PanosuncgError as exc:
        raise PanosuncgError(exc.message, src.display(rel)) from None
    far = np.flatnonzero(np.abs(T[:, :3, 3]).max(axis=1) > MAX_TRANSLATION)
    if far.size:
        raise PanosuncgError(f"pose {far[0]} (0-based) is more than {MAX_TRANSLATION:g} m from the origin", src.display(rel))
    return stamps, T


def validate_submission(src: Source, gt: GroundTruth, problems: Problems) -> Plan:
    """Check a submission's structure, headers and poses against ``gt``.

    Returns:
        The :class:`Plan`: every frame whose header is acceptable and every valid
        trajectory, also when problems were found (they are in ``problems``), so
        that the pixel checks can still report the remaining frames.
    """
    meta = read_meta(src, problems)
    split_of = {s: name for name, scenes in gt.splits.items() for s in scenes}
    scenes = set(gt.scenes)
    trajs_of = defaultdict(list)
    for t in gt.trajectories.values():
        trajs_of[t.scene].append(t.traj)

    frames: dict[str, dict[int, str]] = defaultdict(dict)
    extra: dict[str, list[str]] = defaultdict(list)
    pose_files: dict[str, str] = {}
    ignored, reported = [], set()
    for rel in sorted(src.files):
        parts = rel.split("/")
        if len(parts) == 1:
            if rel != META:
                ignored.append(printable(rel))
                if src.files[rel] > OTHER_MAX_BYTES:
                    problems.add(src.display(rel), f"{src.files[rel]} bytes, over the limit of {OTHER_MAX_BYTES} for a file that is not scored")
            continue
        scene = parts[0]
        if scene not in scenes:
            if scene not in reported:
                reported.add(scene)
                where = f"scene of the {split_of[scene]!r} split, not {gt.split!r}" if scene in split_of else "unknown scene"
                problems.add(src.display(scene), f"{where} (the {gt.split!r} split has {_list(sorted(scenes))})")
            continue
        key = "/".join(parts[:2])
        if key not in gt.trajectories:
            if key not in reported:
                reported.add(key)
                has = _list(sorted(trajs_of[scene])) or "none"
                problems.add(src.display(key), f"unknown trajectory (scene {scene} has {has})")
            continue
        if len(parts) == 3 and parts[2] == "poses.txt":
            pose_files[key] = rel
            continue
        m = FRAME_RE.fullmatch(parts[3]) if len(parts) == 4 and parts[2] == "depth" else None
        if m is None:
            problems.add(src.display(rel), "unexpected file (a trajectory holds depth/NNNNNN.npy or .exr and poses.txt)")
            continue
        index = int(m.group(1))
        if index >= gt.trajectories[key].frames:
            extra[key].append(parts[3])
        elif index in frames[key]:
            problems.add(src.display(rel), f"frame {index:06d} given twice ({frames[key][index]} and {parts[3]})")
        else:
            frames[key][index] = parts[3]

    for key, names in extra.items():
        n = gt.trajectories[key].frames
        problems.add(src.display(f"{key}/depth"), f"{len(names)} extra frame(s) beyond the trajectory's {n} (000000..{n - 1:06d}): {_list(names)}")

    has_depth = any(frames.values()) or bool(extra)
    plan_frames = []
    if has_depth:
        for key, t in gt.trajectories.items():
            have = frames.get(key, {})
            missing = [f"{i:06d}" for i in range(t.frames) if i not in have]
            if missing:
                problems.add(src.display(f"{key}/depth"), f"missing {len(missing)} of {t.frames} frames: {_list(missing)}")
            shapes = expected_shapes(t.height, t.width)
            for index in sorted(have):
                rel = f"{key}/depth/{have[index]}"
                if rel.endswith(".exr") and src.files[rel] > frame_max_bytes(t.height, t.width):
                    problems.add(src.display(rel), f"{src.files[rel]} bytes, over the limit of {frame_max_bytes(t.height, t.width)} for a {t.height}x{t.width} frame")
                    continue
                try:
                    header = read_header(src, rel)
                except PanosuncgError as exc:
                    problems.add(exc.path, exc.message)
                    continue
                ok = header.shape in shapes
                if not ok:
                    want = " or ".join(f"{s}" + (" cubemap" if len(s) == 3 else "") for s in shapes)
                    problems.add(src.display(rel), f"shape {header.shape}, expected {want}")
                if reason := check_dtype(header.dtype):
                    problems.add(src.display(rel), reason)
                    ok = False
                if ok:
                    plan_frames.append(FrameFile(key, index, rel, "cube" if len(header.shape) == 3 else "equi"))

    poses = {}
    if pose_files:
        for key, t in gt.trajectories.items():
            rel = pose_files.get(key)
            if rel is None:
                problems.add(src.display(f"{key}/poses.txt"), "missing (the submission has poses for other trajectories)")
                continue
            try:
                stamps, T = read_tum_source(src, rel, t.frames)
            except PanosuncgError as exc:
                problems.add(exc.path, exc.message)
                continue
            if len(T) != t.frames:
                problems.add(src.display(rel), f"{len(T)} poses, the trajectory has {t.frames} frames (one pose per frame, in frame order)")
                continue
            bad = np.flatnonzero(np.diff(stamps) <= 0)
            if bad.size:
                problems.add(src.display(rel), f"timestamp of pose {bad[0] + 1} is not after pose {bad[0]} (0-based; poses must be in frame order)")
                continue
            poses[key] = T

    if not has_depth and not pose_files and meta is not None:
        problems.add(src.label, "submission has neither depth maps (<scene>/<traj>/depth/NNNNNN.npy) nor poses (<scene>/<traj>/poses.txt)")
    if len(ignored) > IGNORED_LISTED:
        ignored = ignored[:IGNORED_LISTED] + [f"... and {len(ignored) - IGNORED_LISTED} more"]
    return Plan(meta, plan_frames, poses, ignored)
