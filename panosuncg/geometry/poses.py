"""Poses in numpy and TUM trajectory files (SPEC section 1), without torch.

Poses are float64 4x4 homogeneous matrices; ``T_ab`` maps points from frame b to frame
a, so ``T_wc`` is camera-to-world. Quaternions go through scipy's ``Rotation``. The
differentiable torch versions are in :mod:`panosuncg.geometry.transforms`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import write_text


def make_pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Stack rotations [..., 3, 3] and translations [..., 3] into float64 [..., 4, 4]."""
    R = np.asarray(R, dtype=np.float64)
    T = np.zeros((*R.shape[:-2], 4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = t
    T[..., 3, 3] = 1
    return T


def invert_pose_np(T: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms [..., 4, 4], float64."""
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    return make_pose(R, -(R @ T[..., :3, 3:])[..., 0])


def relative_pose_np(T_wa: np.ndarray, T_wb: np.ndarray) -> np.ndarray:
    """T_ab = T_wa^-1 T_wb, [..., 4, 4] float64."""
    return invert_pose_np(T_wa) @ T_wb


def poses_to_tum(T_wc: np.ndarray) -> np.ndarray:
    """[N, 4, 4] -> [N, 7] (tx ty tz qx qy qz qw), unit Hamilton quaternions, scalar last."""
    q = Rotation.from_matrix(T_wc[:, :3, :3]).as_quat()  # scipy: (x, y, z, w)
    q = np.where(q[:, 3:] < 0, -q, q)
    return np.concatenate([T_wc[:, :3, 3], q], axis=1)


def tum_to_poses(tum: np.ndarray) -> np.ndarray:
    """[N, 7] (tx ty tz qx qy qz qw) -> [N, 4, 4] float64."""
    return make_pose(Rotation.from_quat(tum[:, 3:7]).as_matrix(), tum[:, :3])


def write_tum(path: str | os.PathLike, timestamps: np.ndarray, T_wc: np.ndarray, header: str | None = None) -> None:
    """Write a TUM trajectory atomically: ``timestamp tx ty tz qx qy qz qw`` per line.

    Args:
        timestamps: [N] seconds. T_wc: [N, 4, 4] camera-to-world.
        header: optional comment text (each line prefixed with ``# ``).
    """
    rows = poses_to_tum(np.asarray(T_wc, dtype=np.float64))
    lines = [f"# {h}" for h in (header.splitlines() if header else [])]
    lines.append("# timestamp tx ty tz qx qy qz qw")
    lines += [f"{t:.6f} " + " ".join(f"{x:.9f}" for x in r) for t, r in zip(timestamps, rows, strict=True)]
    write_text(path, "\n".join(lines) + "\n")


def read_tum(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a TUM trajectory with strict validation.

    Returns:
        ``(timestamps [N] float64 seconds, T_wc [N, 4, 4] float64)``.
    Raises:
        PanosuncgError naming the file and line for a malformed line, a non-finite
        value, a quaternion far from unit norm, or an empty file.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PanosuncgError("trajectory file not found", path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PanosuncgError(f"unreadable trajectory file ({exc})", path) from None
    rows = []
    for n, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = s.replace(",", " ").split()
        if len(parts) != 8:
            raise PanosuncgError(f"line {n}: expected 8 numbers (timestamp tx ty tz qx qy qz qw), got {len(parts)}", path)
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise PanosuncgError(f"line {n}: not a number in {s!r}", path) from None
        if not np.all(np.isfinite(vals)):
            raise PanosuncgError(f"line {n}: non-finite value", path)
        qn = np.linalg.norm(vals[4:8])
        if abs(qn - 1) > 1e-3:
            raise PanosuncgError(f"line {n}: quaternion norm {qn:.6f} is not 1", path)
        rows.append(vals)
    if not rows:
        raise PanosuncgError("trajectory file has no poses", path)
    arr = np.asarray(rows, dtype=np.float64)
    return arr[:, 0], tum_to_poses(arr[:, 1:])


def level_camera_rotation(yaw: np.ndarray | float) -> np.ndarray:
    """R_wc of a level OpenCV camera whose forward axis has heading ``yaw`` (radians from world +x
    towards +y). yaw = 0 gives columns (x_c, y_c, z_c) = (-y_w, -z_w, +x_w) as in SPEC section 1.

    Returns:
        [..., 3, 3] float64.
    """
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s, z = np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)
    forward = np.stack([c, s, z], -1)
    right = np.stack([s, -c, z], -1)  # forward x world-up
    down = np.broadcast_to(np.array([0.0, 0.0, -1.0]), forward.shape)
    return np.stack([right, down, forward], -1)
