"""The paper's training objective (section 3.4-3.6) and three optional extras.

L_all = L_rec + lambda_pose L_pose + lambda_sm L_sm + lambda_exp L_exp, where

- L_rec, the spherical photometric loss: the target cubemap is back-projected with its
  depth (Psi), moved into each source camera by T_src_tgt, projected onto the source
  sphere and sampled across faces (xi); the error is the explainability-weighted L1,
  averaged over pixels, sources and the 4 scales (each at its own resolution);
- L_pose = mean over batch and sources of sqrt(mean_f ||p'_f - mean_f p'_f||^2), with
  p'_f the 6-vector (t, axis-angle) of face f's pose mapped to the front-face frame;
- L_exp = -mean log X (cross-entropy of the masks against 1), mean over scales;
- L_sm = mean over scales of |second derivatives| of the mean-normalised disparity,
  weighted 1/2**s; derivatives are taken on padded maps, so they continue across faces.

Self-supervised training fixes the unobservable global scale (``depth_norm``, on by
default): the warp uses each target's depth divided by its mean, as in Wang et al.
(CVPR 2018, "direct methods"), so predicted translations come out in units of the mean
depth. Without it the scale random-walks (depth and translation shrinking together)
until the sigmoid saturates and DispNet outputs one flat map. With ground-truth poses
the depth is used as predicted (metric).

Extras (off by default): ``ssim`` uses 0.85 (1 - SSIM)/2 + 0.15 L1 as the per-pixel error,
``min_reproj`` takes the per-pixel minimum over sources instead of the mean,
``automask`` ignores pixels where the un-warped source already matches the target better
than the warped one (monodepth2's static-pixel mask), and ``full_res`` upsamples every
scale's disparity to the input resolution before warping (monodepth2), instead of
comparing downsampled images, so coarse scales see the same parallax in pixels.
``face_warp`` (the paper's "w/o L_pose") warps each target face with its own face's
predicted motion instead of the mean of the six.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from panosuncg.geometry import warp_cube, warp_equi
from panosuncg.models.networks import DepthPoseModel, Mode, make_pad


@dataclass(frozen=True)
class LossWeights:
    """Loss weights and switches (paper defaults)."""

    pose: float = 0.1
    sm: float = 0.04
    exp: float = 0.3
    ssim: bool = False
    min_reproj: bool = False
    automask: bool = False
    depth_norm: bool = True
    full_res: bool = False
    face_warp: bool = False


def _flat(x: Tensor, mode: Mode) -> Tensor:
    """[B, 6, C, h, w] -> [B*6, C, h, w] for cubemaps; equirect tensors pass through."""
    return x.flatten(0, 1) if mode == "cube" else x


def _like(y: Tensor, x: Tensor) -> Tensor:
    """Reshape a flat result back to the leading dimensions of ``x``."""
    return y.reshape(*x.shape[:-3], *y.shape[-3:])


def ssim_error(x: Tensor, y: Tensor, mode: Mode) -> Tensor:
    """(1 - SSIM) / 2 over 3x3 windows, padded across faces / the seam. [N, C, h, w] -> same."""
    pad = make_pad(mode, 1)
    x, y = pad(x), pad(y)
    c1, c2 = 0.01**2, 0.03**2
    mu_x, mu_y = F.avg_pool2d(x, 3, 1), F.avg_pool2d(y, 3, 1)
    sxx = F.avg_pool2d(x * x, 3, 1) - mu_x**2
    syy = F.avg_pool2d(y * y, 3, 1) - mu_y**2
    sxy = F.avg_pool2d(x * y, 3, 1) - mu_x * mu_y
    n = (2 * mu_x * mu_y + c1) * (2 * sxy + c2)
    d = (mu_x**2 + mu_y**2 + c1) * (sxx + syy + c2)
    return ((1 - n / d) / 2).clamp(0, 1)


def photometric_error(pred: Tensor, target: Tensor, mode: Mode, use_ssim: bool = False) -> Tensor:
    """Per-pixel photometric error, mean over channels.

    Args:
        pred, target: [B, 6, C, w, w] (cube) or [B, C, H, W] (equi).
    Returns:
        [B, 6, 1, w, w] or [B, 1, H, W].
    """
    l1 = (pred - target).abs().mean(-3, keepdim=True)
    if not use_ssim:
        return l1
    s = _like(ssim_error(_flat(pred, mode), _flat(target, mode), mode), pred).mean(-3, keepdim=True)
    return 0.85 * s + 0.15 * l1


def smoothness_map(disp: Tensor, mode: Mode) -> Tensor:
    """Per-pixel |d_xx| + |d_yy| + 2 |d_xy| of the disparity divided by its panorama's mean.

    The mean is taken over the whole panorama (all six faces of a cubemap), so a field
    that is continuous across faces stays continuous after normalisation; derivatives
    are taken on padded maps, so they continue across face edges / the seam.

    Args:
        disp: [B, 6, 1, w, w] (cube) or [B, 1, H, W] (equi).
    Returns:
        [B*6, 1, w, w] or [B, 1, H, W].
    """
    d = disp / disp.mean(tuple(range(1, disp.dim())), keepdim=True).clamp_min(1e-7)
    p = make_pad(mode, 1)(_flat(d, mode))
    c = p[..., 1:-1, 1:-1]
    dxx = p[..., 1:-1, 2:] - 2 * c + p[..., 1:-1, :-2]
    dyy = p[..., 2:, 1:-1] - 2 * c + p[..., :-2, 1:-1]
    dxy = (p[..., 2:, 2:] - p[..., 2:, :-2] - p[..., :-2, 2:] + p[..., :-2, :-2]) / 4
    return dxx.abs() + dyy.abs() + 2 * dxy.abs()


def smoothness_loss(disp: Tensor, mode: Mode) -> Tensor:
    """Mean of :func:`smoothness_map` (a scalar); disp [B, 6, 1, w, w] or [B, 1, H, W]."""
    return smoothness_map(disp, mode).mean()


def pose_consistency_loss(face_vec: Tensor, eps: float = 1e-12) -> Tensor:
    """The paper's L_pose: the standard deviation of the six face poses in the panorama frame.

    Args:
        face_vec: [B, 6, n_src, 6] per-face (t, axis-angle) already mapped to the front-face
            frame (see :func:`~panosuncg.models.networks.face_poses_to_panorama`).
    Returns:
        scalar, mean over batch and sources of sqrt(mean_f ||p'_f - mean_f p'_f||^2 + eps).
    """
    dev = face_vec - face_vec.mean(1, keepdim=True)
    return torch.sqrt((dev**2).sum(-1).mean(1) + eps).mean()


def explainability_loss(masks: list[Tensor]) -> Tensor:
    """-mean log X, mean over scales (binary cross-entropy against constant ones)."""
    return torch.stack([F.binary_cross_entropy(m, torch.ones_like(m)) for m in masks]).mean()


def _downsample(x: Tensor, factor: int, mode: Mode) -> Tensor:
    """Area-downsample images [B, (6,) C, h, w] by ``factor`` (block means never cross a face edge)."""
    return _like(F.avg_pool2d(_flat(x, mode), factor), x) if factor > 1 else x


def _upsample(x: Tensor, size: tuple[int, int], mode: Mode) -> Tensor:
    """Bilinear upsampling of maps [B, (6,) C, h, w] to ``size`` (per face for cubemaps)."""
    return _like(F.interpolate(_flat(x, mode), size=size, mode="bilinear", align_corners=False), x)


def compute_losses(model: DepthPoseModel, rgb: Tensor, weights: LossWeights, pose_override: Tensor | None = None) -> dict[str, Tensor]:
    """Run both networks on a snippet batch and evaluate the objective.

    Each scale s compares the target with the sources warped by the scale's own depth,
    at that scale's resolution (images area-downsampled by 2**s), as in SfMLearner.

    Args:
        model: the networks (its ``mode`` fixes the image layout).
        rgb: [B, S, 6, 3, w, w] (cube) or [B, S, 3, H, W] (equi) in [0, 1]; target at S // 2.
        weights: loss weights and switches.
        pose_override: optional T_src_tgt [B, S, 4, 4] (e.g. ground-truth poses) used in the
            warp instead of PoseNet's prediction; rows of the target itself are ignored.
    Returns:
        ``{"loss", "rec", "pose", "sm", "exp"}`` scalars (``loss`` is the weighted sum).
    """
    mode = model.mode
    b, s_len = rgb.shape[:2]
    t = s_len // 2
    src_idx = [i for i in range(s_len) if i != t]
    n_src = len(src_idx)
    tgt, src = rgb[:, t], rgb[:, src_idx]
    disps = model.depth(tgt)
    out = model.pose(tgt, src)
    if pose_override is not None:
        T = pose_override[:, src_idx].to(rgb.dtype)
    elif weights.face_warp and out["face_pose"] is not None:
        T = out["face_pose"]  # [B, n_src, 6, 4, 4]: each target face moved by its own motion
    else:
        T = out["pose"]
    warp = warp_cube if mode == "cube" else warp_equi
    use_masks = weights.exp > 0
    reduce = (lambda e: e.min(0).values) if weights.min_reproj else (lambda e: e.mean(0))
    rec = []
    for s, disp in enumerate(disps):
        if weights.full_res:
            disp = _upsample(disp, tgt.shape[-2:], mode)
        factor = tgt.shape[-1] // disp.shape[-1]
        tgt_s = _downsample(tgt, factor, mode)
        src_s = _downsample(src.flatten(0, 1), factor, mode)  # [B*n_src, ...], batched warp
        depth = model.disp_to_depth(disp)
        if weights.depth_norm and pose_override is None:
            depth = depth / depth.mean(tuple(range(1, depth.dim())), keepdim=True)
        depth = depth.repeat_interleave(n_src, 0)
        warped = warp(src_s, depth, T.flatten(0, 1))
        tgt_rep = tgt_s.repeat_interleave(n_src, 0)
        errs = photometric_error(warped, tgt_rep, mode, weights.ssim)
        errs = errs.reshape(b, n_src, *errs.shape[1:]).transpose(0, 1)  # [n_src, B, ...]
        if use_masks:
            masks = out["masks"][s]  # [B, 6, n_src, h, w] or [B, n_src, H, W]
            if weights.full_res:
                masks = _upsample(masks, tgt.shape[-2:], mode)
            masks = masks.permute(2, 0, 1, 3, 4)[:, :, :, None] if mode == "cube" else masks.transpose(0, 1)[:, :, None]
            loss_map = reduce(errs * masks)
        else:
            loss_map = reduce(errs)
        if weights.automask:
            ident = photometric_error(src_s, tgt_rep, mode, weights.ssim)
            ident = ident.reshape(b, n_src, *ident.shape[1:]).transpose(0, 1)
            loss_map = loss_map * (reduce(errs) < reduce(ident)).to(loss_map.dtype).detach()
        rec.append(loss_map.mean())
    zero = rgb.new_zeros(())
    parts = {
        "rec": torch.stack(rec).mean(),
        "pose": pose_consistency_loss(out["face_pose_vec"]) if out["face_pose_vec"] is not None else zero,
        "sm": torch.stack([smoothness_loss(d, mode) / 2**s for s, d in enumerate(disps)]).mean(),
        "exp": explainability_loss(out["masks"]) if use_masks else zero,
    }
    parts["loss"] = parts["rec"] + weights.pose * parts["pose"] + weights.sm * parts["sm"] + weights.exp * parts["exp"]
    return parts
