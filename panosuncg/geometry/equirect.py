"""Equirectangular pixels <-> angles <-> unit rays (SPEC section 2).

Camera frame is OpenCV (x right, y down, z forward). For an image of height H and
width W = 2H, pixel centre (u + 0.5, v + 0.5) has

    lon = 2*pi*(u + 0.5)/W - pi,   lat = pi*(v + 0.5)/H - pi/2,
    d   = (cos(lat) sin(lon), sin(lat), cos(lat) cos(lon)).

All functions are pure torch, batched over leading dimensions and differentiable.
"""

from __future__ import annotations

import functools
import math

import torch
from torch import Tensor


def pixel_grid_angles(height: int, width: int | None = None, *, device=None, dtype=torch.float32) -> tuple[Tensor, Tensor]:
    """Longitude and latitude of every pixel centre.

    Returns:
        ``(lon, lat)``, each [H, W] radians; lon in (-pi, pi), lat in (-pi/2, pi/2).
    """
    width = 2 * height if width is None else width
    u = torch.arange(width, device=device, dtype=dtype)
    v = torch.arange(height, device=device, dtype=dtype)
    lon = 2 * math.pi * (u + 0.5) / width - math.pi
    lat = math.pi * (v + 0.5) / height - math.pi / 2
    return lon.expand(height, width), lat[:, None].expand(height, width)


def angles_to_rays(lon: Tensor, lat: Tensor) -> Tensor:
    """Unit ray directions in the camera frame.

    Args:
        lon, lat: [...] radians.
    Returns:
        [..., 3] unit vectors (x right, y down, z forward).
    """
    c = torch.cos(lat)
    return torch.stack([c * torch.sin(lon), torch.sin(lat), c * torch.cos(lon)], dim=-1)


def rays_to_angles(d: Tensor, eps: float = 1e-24) -> tuple[Tensor, Tensor]:
    """Inverse of :func:`angles_to_rays` for any non-zero vectors.

    Latitude is ``atan2(y, sqrt(x^2 + z^2))`` rather than ``asin(y / |d|)``: the same
    angle, but asin's derivative is infinite where y / |d| rounds to +-1 (within ~0.02
    degrees of a pole in float32), which turned training gradients into NaN.

    Args:
        d: [..., 3] directions or points in the camera frame (need not be unit).
    Returns:
        ``(lon, lat)``, each [...] radians; lon = atan2(x, z), lat = asin(y / |d|).
    """
    x, y, z = d.unbind(-1)
    rho = torch.sqrt((x * x + z * z).clamp_min(eps))  # clamped inside: sqrt's gradient stays finite at the axis
    return torch.atan2(x, z), torch.atan2(y, rho)


def equirect_rays(height: int, width: int | None = None, *, device=None, dtype=torch.float32) -> Tensor:
    """Unit ray of every pixel centre, [H, W, 3] in the camera frame (cached; read-only)."""
    return _equirect_rays(height, 2 * height if width is None else width, dtype).to(device)


@functools.lru_cache(maxsize=64)
def _equirect_rays(height: int, width: int, dtype: torch.dtype) -> Tensor:
    lon, lat = pixel_grid_angles(height, width, dtype=dtype)
    return angles_to_rays(lon, lat)


def angles_to_pixels(lon: Tensor, lat: Tensor, height: int, width: int | None = None) -> tuple[Tensor, Tensor]:
    """Continuous pixel coordinates (u, v) of angles; pixel centres sit at integers.

    Returns:
        ``(u, v)`` [...]; u in [-0.5, W - 0.5), v in [-0.5, H - 0.5].
    """
    width = 2 * height if width is None else width
    u = (lon + math.pi) * width / (2 * math.pi) - 0.5
    v = (lat + math.pi / 2) * height / math.pi - 0.5
    return u, v


def pixels_to_angles(u: Tensor, v: Tensor, height: int, width: int | None = None) -> tuple[Tensor, Tensor]:
    """Inverse of :func:`angles_to_pixels`: (u, v) [...] -> (lon, lat) [...] radians."""
    width = 2 * height if width is None else width
    lon = 2 * math.pi * (u + 0.5) / width - math.pi
    lat = math.pi * (v + 0.5) / height - math.pi / 2
    return lon, lat


def rays_to_pixels(d: Tensor, height: int, width: int | None = None) -> tuple[Tensor, Tensor]:
    """Project directions/points [..., 3] to continuous equirect pixel coordinates (u, v)."""
    lon, lat = rays_to_angles(d)
    return angles_to_pixels(lon, lat, height, width)


def sample_equirect(image: Tensor, d: Tensor, mode: str = "bilinear") -> Tensor:
    """Sample an equirect image along directions, wrapping across the longitude seam.

    Args:
        image: [B, C, H, W].
        d: [B, ..., 3] directions or points in the camera frame.
        mode: ``"bilinear"`` or ``"nearest"`` (use nearest for depth and labels).
    Returns:
        [B, C, ...] sampled values. Latitude is clamped at the poles.
    """
    b, c, h, w = image.shape
    spatial = d.shape[1:-1]
    u, v = rays_to_pixels(d.reshape(b, -1, 1, 3), h, w)
    # One wrapped column on each side makes bilinear interpolation continuous across the seam.
    padded = torch.cat([image[..., -1:], image, image[..., :1]], dim=-1)
    gx = (u + 1.5) / (w + 2) * 2 - 1
    gy = (v + 0.5) / h * 2 - 1
    grid = torch.stack([gx, gy], dim=-1).to(image.dtype)
    out = torch.nn.functional.grid_sample(padded, grid, mode=mode, padding_mode="border", align_corners=False)
    return out.reshape(b, c, *spatial)


def cos_latitude_weights(height: int, width: int | None = None, *, device=None, dtype=torch.float32) -> Tensor:
    """Solid-angle weights cos(lat) per pixel, [H, W] (rows near the poles cover less sphere)."""
    _, lat = pixel_grid_angles(height, width, device=device, dtype=dtype)
    return torch.cos(lat)
