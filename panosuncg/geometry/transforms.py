"""Rigid transforms and rotations in torch (SPEC section 1).

Poses are 4x4 homogeneous matrices. ``T_ab`` maps points from frame b to frame a,
so ``T_wc`` is camera-to-world and ``relative_pose(T_wa, T_wb) = T_wa^-1 T_wb = T_ab``.
Functions are batched over leading dimensions and differentiable. The numpy
counterparts and TUM trajectory files are in :mod:`panosuncg.geometry.poses`
(no torch import, so the trajectory planner and the file tools start fast).
"""

from __future__ import annotations

import torch
from torch import Tensor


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


def euler_to_matrix(angles: Tensor) -> Tensor:
    """SfMLearner's Euler angles (rx, ry, rz) [..., 3] radians -> R = Rx Ry Rz [..., 3, 3]."""
    c, s = angles.cos(), angles.sin()
    one, zero = torch.ones_like(c[..., 0]), torch.zeros_like(c[..., 0])
    cx, cy, cz = c.unbind(-1)
    sx, sy, sz = s.unbind(-1)
    rx = torch.stack([one, zero, zero, zero, cx, -sx, zero, sx, cx], -1)
    ry = torch.stack([cy, zero, sy, zero, one, zero, -sy, zero, cy], -1)
    rz = torch.stack([cz, -sz, zero, sz, cz, zero, zero, zero, one], -1)
    shape = (*angles.shape[:-1], 3, 3)
    return rx.reshape(shape) @ ry.reshape(shape) @ rz.reshape(shape)


def _se3_v(w: Tensor) -> Tensor:
    """The SE(3) left Jacobian V(w) [..., 3, 3] of rotation vectors w [..., 3] (series near 0)."""
    th = w.norm(dim=-1)[..., None, None]
    K = skew(w)
    small = th < 1e-4
    ths = torch.where(small, torch.ones_like(th), th)
    a = torch.where(small, 0.5 - th**2 / 24, (1 - ths.cos()) / ths**2)
    b = torch.where(small, 1 / 6 - th**2 / 120, (ths - ths.sin()) / ths**3)
    return torch.eye(3, dtype=w.dtype, device=w.device) + a * K + b * (K @ K)


def se3_log(T: Tensor) -> Tensor:
    """Twist (u, w) [..., 6] of rigid transforms T [..., 4, 4]: T = exp([u, w]^)."""
    w = matrix_to_axis_angle(T[..., :3, :3])
    u = torch.linalg.solve(_se3_v(w), T[..., :3, 3:])[..., 0]
    return torch.cat([u, w], -1)


def se3_exp(xi: Tensor) -> Tensor:
    """Inverse of :func:`se3_log`: twists [..., 6] -> T [..., 4, 4]."""
    u, w = xi[..., :3], xi[..., 3:]
    T = torch.zeros(*xi.shape[:-1], 4, 4, dtype=xi.dtype, device=xi.device)
    T[..., :3, :3] = axis_angle_to_matrix(w)
    T[..., :3, 3] = (_se3_v(w) @ u[..., None])[..., 0]
    T[..., 3, 3] = 1
    return T
