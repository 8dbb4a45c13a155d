"""Resizing equirect frames to a training resolution, correctly for each modality.

- Images (RGB): integer downscales average whole pixel blocks (``area``: every output
  pixel is the mean of the ``f x f`` source pixels it covers, exactly the equirect
  pixel footprint); other downscales use antialiased bilinear, upscales plain bilinear.
- Depth, normals and labels: nearest neighbour (``nearest-exact``, the source pixel
  whose centre is nearest the output pixel centre), so depth is never averaged across
  an object edge (no flying pixels), normals stay unit and labels stay labels.

Output width is always twice the height (SPEC section 2).
"""

from __future__ import annotations

import torch.nn.functional as F
from torch import Tensor


def _check(x: Tensor, height: int) -> tuple[int, int]:
    if x.ndim != 4:
        raise ValueError(f"expected [N, C, H, W], got shape {tuple(x.shape)}")
    if height < 2 or height % 2:
        raise ValueError(f"height must be an even number >= 2, got {height}")
    return height, 2 * height


def resize_image(x: Tensor, height: int) -> Tensor:
    """Resize colour images [N, C, H, W] (float) to [N, C, height, 2*height] (see module docstring)."""
    size = _check(x, height)
    h, w = x.shape[-2:]
    if (h, w) == size:
        return x
    if h % height == 0 and w % size[1] == 0:  # area = block mean; avg_pool2d is the fast kernel for it
        return F.avg_pool2d(x, kernel_size=(h // height, w // size[1]))
    return F.interpolate(x, size=size, mode="bilinear", align_corners=False, antialias=height < h)


def resize_nearest(x: Tensor, height: int) -> Tensor:
    """Resize depth, normals or labels [N, C, H, W] by nearest neighbour; keeps the dtype."""
    size = _check(x, height)
    if tuple(x.shape[-2:]) == size:
        return x
    out = F.interpolate(x.float(), size=size, mode="nearest-exact")
    return out.to(x.dtype)
