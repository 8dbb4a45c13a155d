"""Geometric consistency of consecutive frames: does the ground truth explain the images?

Frame s (e.g. t+1) is warped into frame t with t's ground-truth range depth and the
relative pose ``T_s_t`` (the geometry module's Psi and xi, as in :func:`warp_equi`).
Where the scene point of a target pixel is visible in the source too, the warped colour
must match the target up to render noise (both are compared after a 3x3 box filter).
Visibility is decided by depth alone: the source's depth sampled where the point lands
must equal the point's range in the source camera (within ``rel_tol``); otherwise the
pixel is occluded (or the pose or depth is wrong).

The same warp under deliberately wrong poses (``T_s_t`` offset by each of
:data:`PERTURBATIONS`: +-5 degrees about each camera axis, +-0.2 m along each) gives the
error of a mismatched geometry on the same pixels. The ground truth must be a clear
local minimum of the photometric error:
``ratio = error(ground truth) / min(error(perturbed))`` is about 0.3-0.6 for a correct
dataset (lower at higher resolution), and near or above 1 when a pose, a depth map or a
frame is wrong (some perturbation then moves the pose closer to the truth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from panosuncg.geometry import (
    cos_latitude_weights,
    depth_to_points_equi,
    make_pose,
    sample_equirect,
    transform_points,
)
from panosuncg.geometry.transforms import axis_angle_to_matrix


def perturbations(rotation_deg: float = 5.0, translation_m: float = 0.2) -> np.ndarray:
    """The wrong-pose offsets: rotations of +-``rotation_deg`` about each source-camera
    axis and translations of +-``translation_m`` along each, float64 [12, 4, 4]."""
    eye = np.eye(3)
    signed = np.concatenate([eye, -eye])  # [6, 3]
    rots = axis_angle_to_matrix(torch.as_tensor(signed * math.radians(rotation_deg))).numpy()
    return np.concatenate([make_pose(rots, np.zeros((6, 3))), make_pose(np.broadcast_to(eye, (6, 3, 3)), signed * translation_m)])


PERTURBATIONS = perturbations()


@dataclass(frozen=True)
class PairConsistency:
    """Result of :func:`pair_consistency` (errors are cos-latitude weighted mean L1 of RGB in [0, 1]).

    Attributes:
        error: photometric error of the ground-truth warp on consistent pixels.
        error_wrong: the smallest error of the perturbed warps on the same pixels.
        ratio: ``error / error_wrong`` (nan when no pixel is consistent).
        consistent: fraction of the target's valid pixels that are depth-consistent.
    """

    error: float
    error_wrong: float
    ratio: float
    consistent: float


def warp_to_target(rgb_src: Tensor, depth_src: Tensor, depth_tgt: Tensor, T_src_tgt: Tensor,
                   rel_tol: float = 0.05) -> tuple[Tensor, Tensor]:
    """Warp the source image into the target view and find the depth-consistent pixels.

    Args:
        rgb_src: [B, C, H, W] source image.
        depth_src, depth_tgt: [B, 1, H, W] range depth, metres, 0 = invalid.
        T_src_tgt: [B, 4, 4] maps target-camera points to the source camera.
        rel_tol: largest relative range mismatch still counted as visible.
    Returns:
        ``(warped [B, C, H, W], consistent [B, 1, H, W] bool)``.
    """
    pts = transform_points(T_src_tgt, depth_to_points_equi(depth_tgt))  # [B, H, W, 3], source frame
    warped = sample_equirect(rgb_src, pts, mode="bilinear")
    seen = sample_equirect(depth_src, pts, mode="nearest")[:, 0]  # [B, H, W]
    rng = pts.norm(dim=-1)
    ok = (depth_tgt[:, 0] > 0) & (seen > 0) & ((seen - rng).abs() <= rel_tol * rng)
    return warped, ok[:, None]


def _box3(x: Tensor) -> Tensor:
    return torch.nn.functional.avg_pool2d(x, 3, stride=1, padding=1, count_include_pad=False)


def pair_consistency(rgb_tgt: np.ndarray, depth_tgt: np.ndarray, rgb_src: np.ndarray, depth_src: np.ndarray,
                     T_src_tgt: np.ndarray, wrong: np.ndarray = PERTURBATIONS,
                     rel_tol: float = 0.05) -> tuple[PairConsistency, dict[str, np.ndarray]]:
    """Photometric check of one frame pair (see module docstring).

    Args:
        rgb_tgt, rgb_src: uint8 [H, W, 3] sRGB equirect frames.
        depth_tgt, depth_src: float32 [H, W] range depth, metres.
        T_src_tgt: [4, 4] ground-truth relative pose (``inv(T_w_src) @ T_w_tgt``).
        wrong: [K, 4, 4] offsets applied on the source side to make the wrong poses.
    Returns:
        ``(result, images)``; images holds the ground-truth warp ``"warped"`` (float32
        [H, W, 3] in [0, 1]), float32 [H, W] per-pixel L1 maps ``"error"`` and
        ``"error_wrong"`` (of the best perturbation; 0 off the mask) and bool ``"consistent"``.
    """
    def img(a):
        return torch.tensor(a).permute(2, 0, 1)[None].float() / 255

    def dep(a):
        return torch.tensor(a, dtype=torch.float32)[None, None]

    tgt, src, dt, ds = img(rgb_tgt), img(rgb_src), dep(depth_tgt), dep(depth_src)
    k = len(wrong)
    T = torch.as_tensor(np.concatenate([T_src_tgt[None], wrong @ T_src_tgt]), dtype=torch.float32)
    with torch.no_grad():
        warped, ok = warp_to_target(src.expand(k + 1, -1, -1, -1), ds.expand(k + 1, -1, -1, -1),
                                    dt.expand(k + 1, -1, -1, -1), T, rel_tol)
    mask = ok[0, 0]
    # compare 3x3 box-filtered images: render noise and sub-pixel resampling error average
    # out, misalignment by a perturbation (several pixels) does not
    err = (_box3(warped) - _box3(tgt)).abs().mean(1) * mask  # [K + 1, H, W]
    wts = cos_latitude_weights(*mask.shape) * mask
    total = float(wts.sum())
    means = (err * wts).sum((1, 2)) / total if total > 0 else torch.full((k + 1,), math.nan)
    best = int(means[1:].argmin()) + 1 if total > 0 else 1
    e, eb = float(means[0]), float(means[best])
    valid = int((dt > 0).sum())
    result = PairConsistency(e, eb, e / eb if eb > 0 else math.nan, float(mask.sum()) / valid if valid else 0.0)
    return result, {"warped": warped[0].permute(1, 2, 0).numpy(), "error": err[0].numpy(), "error_wrong": err[best].numpy(), "consistent": mask.numpy()}
