"""Cubemaps (SPEC section 3): faces, rays, and equirect <-> cube conversion (the paper's Phi).

Faces are stored in the paper's order ``FACES = (back, down, front, left, right, up)``
as [..., 6, C, w, w] tensors. Face f's camera-to-panorama rotation is E(theta_f);
face pixel (i, j) (row, column) looks along ``R_f @ (j + 0.5 - w/2, i + 0.5 - w/2, w/2)``.

Depth conversion uses nearest-neighbour sampling: range is the same quantity in both
projections, and nearest never averages across a depth edge (no flying pixels).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import torch
from torch import Tensor

from panosuncg.geometry.equirect import equirect_rays, sample_equirect

FACES: tuple[str, ...] = ("back", "down", "front", "left", "right", "up")
FRONT = FACES.index("front")


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def face_rotations_np() -> np.ndarray:
    """E(theta_f) for the six faces in FACES order, float64 [6, 3, 3] (face camera -> panorama)."""
    rots = [_ry(math.pi), _rx(-math.pi / 2), np.eye(3), _ry(-math.pi / 2), _ry(math.pi / 2), _rx(math.pi / 2)]
    return np.round(np.stack(rots), 12)


def face_rotations(*, device=None, dtype=torch.float32) -> Tensor:
    """E(theta_f) as a torch tensor [6, 3, 3]."""
    return torch.as_tensor(face_rotations_np(), device=device, dtype=dtype)


def face_rays(w: int, *, device=None, dtype=torch.float32, normalize: bool = True) -> Tensor:
    """Ray of every face pixel centre in the panorama camera frame, [6, w, w, 3].

    With ``normalize=False`` the rays are the points on the cube of half-size w/2
    (in pixel units), useful for cube-surface geometry. Cached per (w, dtype, normalize);
    treat the result as read-only.
    """
    return _face_rays(w, dtype, normalize).to(device)


@functools.lru_cache(maxsize=64)
def _face_rays(w: int, dtype: torch.dtype, normalize: bool) -> Tensor:
    device = None
    idx = torch.arange(w, device=device, dtype=dtype) + 0.5 - w / 2
    i, j = torch.meshgrid(idx, idx, indexing="ij")
    local = torch.stack([j, i, torch.full_like(i, w / 2)], dim=-1)  # [w, w, 3]
    rays = torch.einsum("fab,ijb->fija", face_rotations(device=device, dtype=dtype), local)
    return torch.nn.functional.normalize(rays, dim=-1) if normalize else rays


def rays_to_cube(d: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Which face a direction hits and where.

    Args:
        d: [..., 3] non-zero directions in the panorama camera frame.
    Returns:
        ``(face, x, y)``: face index [...] (long, FACES order) and the continuous
        face coordinates normalised to [-1, 1] (x along face-right, y along face-down),
        so that pixel column = (x + 1) * w/2 - 0.5 and row = (y + 1) * w/2 - 0.5.
    """
    rot = face_rotations(device=d.device, dtype=d.dtype)  # [6, 3, 3]
    local = torch.einsum("fba,...b->...fa", rot, d)  # R_f^T d for every face, [..., 6, 3]
    face = local[..., 2].argmax(dim=-1)
    sel = torch.gather(local, -2, face[..., None, None].expand(*face.shape, 1, 3)).squeeze(-2)
    z = sel[..., 2].clamp_min(1e-12)
    return face, sel[..., 0] / z, sel[..., 1] / z


def sample_cube(cube: Tensor, d: Tensor, mode: str = "bilinear") -> Tensor:
    """Sample a cubemap along directions, interpolating continuously across face edges.

    Args:
        cube: [B, 6, C, w, w] faces in FACES order.
        d: [B, ..., 3] directions or points in the panorama camera frame.
        mode: ``"bilinear"`` or ``"nearest"``.
    Returns:
        [B, C, ...] sampled values.
    """
    from panosuncg.geometry.padding import cube_pad

    b, _, c, w, _ = cube.shape
    spatial = d.shape[1:-1]
    face, x, y = rays_to_cube(d.reshape(b, -1, 3))
    # Atlas of the six faces, each padded by one pixel from its neighbours, side by side.
    padded = cube_pad(cube.reshape(b * 6, c, w, w), 1).reshape(b, 6, c, w + 2, w + 2)
    atlas = padded.permute(0, 2, 3, 1, 4).reshape(b, c, w + 2, 6 * (w + 2))
    # grid_sample (align_corners=False) coordinates: pixel k spans [k, k + 1]; +1 for the pad
    col = (x + 1) * w / 2 + 1 + face * (w + 2)
    row = (y + 1) * w / 2 + 1
    gx = col / (6 * (w + 2)) * 2 - 1
    gy = row / (w + 2) * 2 - 1
    grid = torch.stack([gx, gy], dim=-1)[:, :, None, :].to(cube.dtype)
    out = torch.nn.functional.grid_sample(atlas, grid, mode=mode, padding_mode="border", align_corners=False)
    return out.reshape(b, c, *spatial)


def equi_to_cube(equi: Tensor, w: int | None = None, mode: str = "bilinear") -> Tensor:
    """Phi: equirect [B, C, H, W] -> cubemap [B, 6, C, w, w] (default w = H/2).

    Use ``mode="nearest"`` for depth, labels and masks.
    """
    b, c, h, _ = equi.shape
    w = h // 2 if w is None else w
    rays = face_rays(w, device=equi.device, dtype=equi.dtype)  # [6, w, w, 3]
    out = sample_equirect(equi, rays.expand(b, *rays.shape), mode=mode)  # [B, C, 6, w, w]
    return out.permute(0, 2, 1, 3, 4).contiguous()


def cube_to_equi(cube: Tensor, height: int | None = None, width: int | None = None, mode: str = "bilinear") -> Tensor:
    """Phi^-1: cubemap [B, 6, C, w, w] -> equirect [B, C, H, W] (default H = 2w, W = 2H)."""
    b, _, _, w, _ = cube.shape
    height = 2 * w if height is None else height
    width = 2 * height if width is None else width
    rays = equirect_rays(height, width, device=cube.device, dtype=cube.dtype)
    return sample_cube(cube, rays.expand(b, *rays.shape), mode=mode)


@functools.cache
def _face_solid_angle_np(w: int) -> np.ndarray:
    rays = face_rays(w, dtype=torch.float64, normalize=False).numpy()
    r = np.linalg.norm(rays, axis=-1)
    return ((w / 2) / r**3)[0]  # d(omega) per pixel ~ cos(theta)/r^2, identical on every face


def cube_pixel_weights(w: int, *, device=None, dtype=torch.float32) -> Tensor:
    """Relative solid angle of each face pixel, [w, w], normalised to mean 1."""
    a = _face_solid_angle_np(w)
    return torch.as_tensor(a / a.mean(), device=device, dtype=dtype)


def equi_to_cube_np(equi: np.ndarray, w: int | None = None, mode: str = "bilinear") -> np.ndarray:
    """numpy wrapper: [H, W] or [H, W, C] -> [6, w, w] or [6, w, w, C] (files' layout)."""
    t = torch.from_numpy(np.ascontiguousarray(equi, dtype=np.float32))
    t = t[None, None] if t.ndim == 2 else t.permute(2, 0, 1)[None]
    out = equi_to_cube(t, w, mode)[0]  # [6, C, w, w]
    return out[:, 0].numpy() if equi.ndim == 2 else out.permute(0, 2, 3, 1).numpy()


def cube_to_equi_np(cube: np.ndarray, height: int | None = None, mode: str = "bilinear") -> np.ndarray:
    """numpy wrapper: [6, w, w] or [6, w, w, C] -> [H, W] or [H, W, C]."""
    t = torch.from_numpy(np.ascontiguousarray(cube, dtype=np.float32))
    t = t[None, :, None] if t.ndim == 3 else t.permute(0, 3, 1, 2)[None]
    out = cube_to_equi(t, height, mode=mode)[0]  # [C, H, W]
    return out[0].numpy() if cube.ndim == 3 else out.permute(1, 2, 0).numpy()
