"""Rigid transforms, rotations and TUM trajectory files (SPEC section 1).

Poses are 4x4 homogeneous matrices. ``T_ab`` maps points from frame b to frame a,
so ``T_wc`` is camera-to-world and ``relative_pose(T_wa, T_wb) = T_wa^-1 T_wb = T_ab``.
torch functions are batched over leading dimensions and differentiable; numpy
functions (TUM I/O, quaternions via scipy's Rotation) serve files and the renderer.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from torch import Tensor

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import write_text

# ---------------------------------------------------------------- torch (differentiable)


def invert_pose(T: Tensor) -> Tensor:
    """Inverse of rigid transforms [..., 4, 4] (uses R^T, not a general inverse)."""
    R, t = T[..., :3, :3], T[..., :3, 3:]
    Rt = R.transpose(-1, -2)
    out = torch.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3:] = -Rt @ t
    out[..., 3, 3] = 1
    return out


def relative_pose(T_wa: Tensor, T_wb: Tensor) -> Tensor:
    """T_ab = T_wa^-1 T_wb [..., 4, 4]: maps points in frame b to frame a."""
    return invert_pose(T_wa) @ T_wb


def transform_points(T: Tensor, p: Tensor) -> Tensor:
    """Apply T [B, 4, 4] to points p [B, ..., 3] -> [B, ..., 3]."""
    b = p.shape[0]
    flat = p.reshape(b, -1, 3)
    out = flat @ T[:, :3, :3].transpose(-1, -2) + T[:, None, :3, 3]
    return out.reshape(p.shape)


def skew(v: Tensor) -> Tensor:
    """[..., 3] -> [..., 3, 3] cross-product matrices."""
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack([o, -z, y, z, o, -x, -y, x, o], dim=-1).reshape(*v.shape, 3)


def axis_angle_to_matrix(aa: Tensor) -> Tensor:
    """Rodrigues: axis-angle [..., 3] (radians) -> rotation matrices [..., 3, 3]; smooth at 0."""
    theta2 = (aa * aa).sum(-1, keepdim=True)[..., None]
    theta = torch.sqrt(theta2.clamp_min(1e-24))
    small = theta2 < 1e-8
    a = torch.where(small, 1 - theta2 / 6, torch.sin(theta) / theta)
    b = torch.where(small, 0.5 - theta2 / 24, (1 - torch.cos(theta)) / theta2.clamp_min(1e-24))
    K = skew(aa)
    eye = torch.eye(3, dtype=aa.dtype, device=aa.device).expand(K.shape)
    return eye + a * K + b * (K @ K)


def matrix_to_axis_angle(R: Tensor) -> Tensor:
    """Rotation matrices [..., 3, 3] -> axis-angle [..., 3] radians (via quaternions, stable near pi)."""
    return quaternion_to_axis_angle(matrix_to_quaternion(R))


def matrix_to_quaternion(R: Tensor) -> Tensor:
    """Rotation matrices [..., 3, 3] -> unit quaternions [..., 4] as (x, y, z, w), w >= 0."""
    m = R
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    cands = torch.stack(
        [
            torch.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1], 1 + tr], -1),
            torch.stack([1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2], m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 2, 1] - m[..., 1, 2]], -1),
            torch.stack([m[..., 0, 1] + m[..., 1, 0], 1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2], m[..., 1, 2] + m[..., 2, 1], m[..., 0, 2] - m[..., 2, 0]], -1),
            torch.stack([m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1], 1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2], m[..., 1, 0] - m[..., 0, 1]], -1),
        ],
        dim=-2,
    )  # [..., 4, 4]; row k is 4*q*q_k for the k-th largest-component choice
    diag = torch.stack([tr, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    best = diag.argmax(-1)
    q = torch.gather(cands, -2, best[..., None, None].expand(*best.shape, 1, 4)).squeeze(-2)
    q = torch.nn.functional.normalize(q, dim=-1)
    return torch.where(q[..., 3:] < 0, -q, q)


def quaternion_to_axis_angle(q: Tensor) -> Tensor:
    """Unit quaternions (x, y, z, w) [..., 4] -> axis-angle [..., 3] radians."""
    q = torch.where(q[..., 3:] < 0, -q, q)
    v, w = q[..., :3], q[..., 3]
    n = v.norm(dim=-1)
    angle = 2 * torch.atan2(n, w)
    scale = torch.where(n < 1e-8, 2 / w.clamp_min(1e-12), angle / n.clamp_min(1e-12))
    return v * scale[..., None]


def rotation_angle(R: Tensor) -> Tensor:
    """Angle of rotations [..., 3, 3] in radians (the norm of the SO(3) log), in [0, pi]."""
    return matrix_to_axis_angle(R).norm(dim=-1)


def pose_vec_to_matrix(vec: Tensor) -> Tensor:
    """(tx, ty, tz, rx, ry, rz) [..., 6] (metres, axis-angle radians) -> T [..., 4, 4]."""
    T = torch.zeros(*vec.shape[:-1], 4, 4, dtype=vec.dtype, device=vec.device)
    T[..., :3, :3] = axis_angle_to_matrix(vec[..., 3:])
    T[..., :3, 3] = vec[..., :3]
    T[..., 3, 3] = 1
    return T


def matrix_to_pose_vec(T: Tensor) -> Tensor:
    """Inverse of :func:`pose_vec_to_matrix`: T [..., 4, 4] -> [..., 6]."""
    return torch.cat([T[..., :3, 3], matrix_to_axis_angle(T[..., :3, :3])], dim=-1)


# ---------------------------------------------------------------- numpy and files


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
