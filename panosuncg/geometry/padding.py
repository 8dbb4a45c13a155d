"""Cube padding (Cheng et al., CVPR 2018): pad each face with its neighbours' pixels.

The padded pixels are found geometrically rather than from a hand-written edge table:
a pixel k steps beyond an edge of face f is the pixel k steps into the neighbouring
face across that edge, i.e. the cube surface is unfolded across the edge. Corner
pixels (beyond two edges at once) fold both excesses onto the cube edge that runs
backwards from the corner, so they take a pixel at the seam of the two neighbours.
The result is an index table per (w, pad), so the padding is a single gather and
fully differentiable.
"""

from __future__ import annotations

import functools

import torch
from torch import Tensor, nn

from panosuncg.geometry.cubemap import face_rotations, rays_to_cube


@functools.cache
def _pad_index(w: int, pad: int) -> Tensor:
    """Flat source index into [6 * w * w] for every pixel of the padded faces, [6, w+2p, w+2p]."""
    half = w / 2
    idx = torch.arange(-pad, w + pad, dtype=torch.float64) + 0.5 - half
    y, x = torch.meshgrid(idx, idx, indexing="ij")
    ex = (x.abs() - half).clamp_min(0)
    ey = (y.abs() - half).clamp_min(0)
    # Unfolded point on the cube surface, in each face's local frame (right, down, forward).
    local = torch.stack([x.clamp(-half, half), y.clamp(-half, half), half - ex - ey], dim=-1)
    points = torch.einsum("fab,ijb->fija", face_rotations(dtype=torch.float64), local)
    face, fx, fy = rays_to_cube(points)
    col = torch.floor((fx + 1) * half).long().clamp(0, w - 1)
    row = torch.floor((fy + 1) * half).long().clamp(0, w - 1)
    return (face * w * w + row * w + col).contiguous()


def cube_pad(x: Tensor, pad: int) -> Tensor:
    """Cube-pad stacked faces.

    Args:
        x: [B*6, C, w, w], faces of each cubemap consecutive in FACES order.
        pad: pad width in pixels (>= 0, at most w).
    Returns:
        [B*6, C, w + 2*pad, w + 2*pad].
    """
    if pad == 0:
        return x
    n, c, h, w = x.shape
    if h != w or n % 6:
        raise ValueError(f"cube_pad expects [B*6, C, w, w], got {tuple(x.shape)}")
    if pad > w:
        raise ValueError(f"pad {pad} larger than face size {w}")
    b = n // 6
    index = _pad_index(w, pad).to(x.device)
    if c > 1 and x.is_contiguous(memory_format=torch.channels_last):
        # [B*6, w, w, C] in memory: the six faces are one [B, 6*w*w, C] view, so the gather is
        # the only copy and its result is channels-last again
        flat = x.permute(0, 2, 3, 1).reshape(b, 6 * w * w, c)
        out = flat.index_select(1, index.reshape(-1))
        return out.reshape(n, w + 2 * pad, w + 2 * pad, c).permute(0, 3, 1, 2)
    flat = x.reshape(b, 6, c, w * w).transpose(1, 2).reshape(b, c, 6 * w * w)
    out = flat.index_select(2, index.reshape(-1)).reshape(b, c, 6, w + 2 * pad, w + 2 * pad)
    return out.transpose(1, 2).reshape(n, c, w + 2 * pad, w + 2 * pad)


class CubePad(nn.Module):
    """``nn.Module`` form of :func:`cube_pad`: [B*6, C, w, w] -> [B*6, C, w+2p, w+2p]."""

    def __init__(self, pad: int):
        super().__init__()
        self.pad = int(pad)

    def forward(self, x: Tensor) -> Tensor:
        return cube_pad(x, self.pad)

    def extra_repr(self) -> str:
        return f"pad={self.pad}"
