"""The paper's Psi (depth -> point cloud) and xi (points -> sphere -> sampled image).

Depth is range (SPEC section 4): a pixel's 3-D point is its unit ray times its depth.
Warping the source image into the target view, for the photometric loss and the
dataset checker, is ``xi(T_src_tgt . Psi(D_tgt), I_src)``: target points are moved
into the source camera frame and the source image is sampled where they land on the
source sphere. Nothing is projected outside the image: the sphere has no border.
"""

from __future__ import annotations

from torch import Tensor

from panosuncg.geometry.cubemap import face_rays, sample_cube
from panosuncg.geometry.equirect import equirect_rays, sample_equirect
from panosuncg.geometry.transforms import transform_points


def depth_to_points_equi(depth: Tensor) -> Tensor:
    """Psi for equirect range depth.

    Args:
        depth: [B, 1, H, W] metres (range).
    Returns:
        [B, H, W, 3] points in the camera frame, metres.
    """
    _, _, h, w = depth.shape
    rays = equirect_rays(h, w, device=depth.device, dtype=depth.dtype)
    return rays * depth[:, 0, :, :, None]


def depth_to_points_cube(depth: Tensor) -> Tensor:
    """Psi for cubemap range depth.

    Args:
        depth: [B, 6, 1, w, w] metres (range along each face pixel's ray).
    Returns:
        [B, 6, w, w, 3] points in the panorama camera frame, metres.
    """
    w = depth.shape[-1]
    rays = face_rays(w, device=depth.device, dtype=depth.dtype)
    return rays * depth[:, :, 0, :, :, None]


def warp_equi(src: Tensor, depth_tgt: Tensor, T_src_tgt: Tensor, mode: str = "bilinear") -> Tensor:
    """Synthesise the target view from the source equirect image.

    Args:
        src: [B, C, H, W] source image.
        depth_tgt: [B, 1, H, W] target range depth, metres.
        T_src_tgt: [B, 4, 4] maps target-camera points to source-camera points.
    Returns:
        [B, C, H, W] source sampled at the target's reprojected points.
    """
    points = transform_points(T_src_tgt, depth_to_points_equi(depth_tgt))
    return sample_equirect(src, points, mode=mode)


def warp_cube(src: Tensor, depth_tgt: Tensor, T_src_tgt: Tensor, mode: str = "bilinear") -> Tensor:
    """Cubemap version of :func:`warp_equi`, sampling across faces.

    Args:
        src: [B, 6, C, w, w]. depth_tgt: [B, 6, 1, w, w] metres. T_src_tgt: [B, 4, 4], or
            [B, 6, 4, 4] for one motion per target face (each face's points moved by its own).
    Returns:
        [B, 6, C, w, w].
    """
    points = depth_to_points_cube(depth_tgt)  # [B, 6, w, w, 3]
    if T_src_tgt.dim() == 4:
        R, t = T_src_tgt[:, :, None, :3, :3], T_src_tgt[:, :, None, None, :3, 3]
        points = (points.flatten(2, 3)[..., None, :] @ R.transpose(-1, -2))[..., 0, :].reshape(points.shape) + t
    else:
        points = transform_points(T_src_tgt, points)
    return sample_cube(src, points, mode=mode).permute(0, 2, 1, 3, 4)
