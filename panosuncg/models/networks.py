"""DispNet and PoseNet (SfMLearner backbones) with cube padding (the paper's section 3.3).

Both networks run on stacked images ``[N, C, h, w]``. In ``"cube"`` mode N = B*6 (the six
faces of each cubemap consecutive, in FACES order) and every convolution is preceded by
:class:`~panosuncg.geometry.CubePad`, so the faces form one continuous sphere; in
``"equi"`` mode N = B (equirect images) and the padding is the paper's zero padding
(``pad="zero"``, the EQUI baseline) or, as a named extra, circular along longitude and
replicate at the poles (``pad="circular"``). Convolutions themselves never pad
(``padding=0``). There is no pooling layer: downsampling is by stride-2 convolutions, as
in SfMLearner; upsampling is nearest for features and bilinear for disparities (for cube
and circular padding pad-interpolate-crop, so it reads across face edges / the seam).
"""

from __future__ import annotations

import math
from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from panosuncg.geometry import (
    CubePad,
    euler_to_matrix,
    face_rotations,
    matrix_to_axis_angle,
    pose_vec_to_matrix,
)

Mode = Literal["cube", "equi"]
Pad = Literal["cube", "circular", "zero"]
POSE_SCALE = 0.01  # PoseNet output scaling (SfMLearner)
N_SCALES = 4  # disparity / explainability outputs at 1, 1/2, 1/4, 1/8 resolution


class EquiPad(nn.Module):
    """Equirect padding: circular along longitude (width), replicate at the poles (height)."""

    def __init__(self, pad: int):
        super().__init__()
        self.pad = int(pad)

    def forward(self, x: Tensor) -> Tensor:
        p = self.pad
        x = F.pad(x, (p, p, 0, 0), mode="circular")
        return F.pad(x, (0, 0, p, p), mode="replicate")

    def extra_repr(self) -> str:
        return f"pad={self.pad}"


def make_pad(mode: Mode | Pad, pad: int) -> nn.Module:
    """The one padding factory: CubePad for ``"cube"``, :class:`EquiPad` for ``"equi"`` or
    ``"circular"``, zeros for ``"zero"`` (the paper's EQUI network)."""
    if pad == 0:
        return nn.Identity()
    if mode == "cube":
        return CubePad(pad)
    if mode in ("equi", "circular"):
        return EquiPad(pad)
    if mode == "zero":
        return nn.ZeroPad2d(pad)
    raise ValueError(f"unknown padding {mode!r}")


def net_padding(mode: Mode, equi_pad: Pad = "zero") -> Pad:
    """The networks' padding: cube padding for cubemaps, ``equi_pad`` for equirect images."""
    if mode == "cube":
        return "cube"
    if equi_pad not in ("zero", "circular"):
        raise ValueError(f"equirect padding must be 'zero' or 'circular', got {equi_pad!r}")
    return equi_pad


def conv(mode: Mode, cin: int, cout: int, k: int, stride: int = 1, act: str | None = "relu") -> nn.Sequential:
    """Pad(k // 2) -> Conv2d(k, stride, padding=0) [-> ReLU or ELU]."""
    layers: list[nn.Module] = [make_pad(mode, k // 2), nn.Conv2d(cin, cout, k, stride, padding=0)]
    if act is not None:
        layers.append({"relu": nn.ReLU, "elu": nn.ELU}[act](inplace=True))
    return nn.Sequential(*layers)


def upconv(mode: Pad, cin: int, cout: int, decoder: str, act: str = "relu") -> nn.Module:
    """A decoder's x2 upsampling stage (see :func:`up`): a padded 3x3 conv applied after a
    nearest x2, or SfMLearner's 3x3 stride-2 transposed conv (``decoder="deconv"``, which
    zero-pads at face edges / the border)."""
    if decoder == "nearest_conv":
        return conv(mode, cin, cout, 3, 1, act)
    if decoder == "deconv":
        return nn.Sequential(nn.ConvTranspose2d(cin, cout, 3, 2, padding=1, output_padding=1), {"relu": nn.ReLU, "elu": nn.ELU}[act](inplace=True))
    raise ValueError(f"decoder must be 'nearest_conv' or 'deconv', got {decoder!r}")


def up(stage: nn.Module, x: Tensor) -> Tensor:
    """Run an :func:`upconv` stage: transposed convs upsample themselves, the others after nearest x2."""
    if isinstance(stage[0], nn.ConvTranspose2d):
        return stage(x)
    return stage(F.interpolate(x, scale_factor=2, mode="nearest"))


class Upsample(nn.Module):
    """Bilinear upsampling by an integer factor that interpolates across face edges / the seam.

    Pads one pixel with the mode's padding, upsamples (align_corners=False), then crops
    ``factor`` pixels per side: inside the image this equals plain bilinear upsampling,
    and at the borders it reads the true neighbours instead of clamping.
    """

    def __init__(self, mode: Mode | Pad, factor: int = 2):
        super().__init__()
        self.factor = int(factor)
        # zero padding would darken the borders: plain (edge-clamped) bilinear, as SfMLearner
        self.pad = None if mode == "zero" else make_pad(mode, 1)

    def forward(self, x: Tensor) -> Tensor:
        f = self.factor
        if f == 1:
            return x
        if self.pad is None:
            return F.interpolate(x, scale_factor=f, mode="bilinear", align_corners=False)
        y = F.interpolate(self.pad(x), scale_factor=f, mode="bilinear", align_corners=False)
        return y[..., f:-f, f:-f]


def _channels(base: list[int], width_mult: float, levels: int) -> list[int]:
    return [max(4, round(c * width_mult)) for c in base[:levels]]


class DispNet(nn.Module):
    """SfMLearner's DispNetS: encoder-decoder with skips, sigmoid disparity at 4 scales.

    Changes from SfMLearner, for stable training from scratch: ELU instead of ReLU (as
    monodepth), so decoder units cannot die when an early, consistent gradient pushes the
    whole disparity map one way; ``init_disp`` sets the output biases so the untrained
    network predicts that disparity everywhere (see DepthPoseModel); and ``center``
    (for scale-free, self-supervised training) subtracts each panorama's mean logit and
    adds the initial one, so the unobservable global level cannot drift the sigmoid into
    saturation (measured: it does within ~10^3 steps, and the map goes flat).

    Args:
        mode: ``"cube"`` or ``"equi"``.
        width_mult: channel multiplier (1.0 = SfMLearner's 32..512 channels).
        pad: the layers' padding (default: :func:`net_padding` of ``mode``).
        act: ``"elu"`` (default) or ``"relu"`` (SfMLearner's).
        decoder: ``"nearest_conv"`` (default) or ``"deconv"``, see :func:`upconv`.
        levels: number of stride-2 stages (4..7); input height and width must be
            divisible by 2**levels.
    Input ``[N, 3, h, w]`` in [0, 1]; output a list of ``N_SCALES`` disparities in (0, 1),
    ``[N, 1, h / 2**s, w / 2**s]`` for s = 0..3 (finest first).
    """

    KERNELS = (7, 5, 3, 3, 3, 3, 3)

    def __init__(self, mode: Mode = "cube", width_mult: float = 1.0, levels: int = 7, init_disp: float = 0.5, center: bool = False, pad: Pad | None = None, act: str = "elu", decoder: str = "nearest_conv"):
        super().__init__()
        if not N_SCALES <= levels <= 7:
            raise ValueError(f"levels must be in [{N_SCALES}, 7], got {levels}")
        self.mode, self.levels, self.center = mode, levels, center
        self.init_logit = math.log(init_disp / (1 - init_disp))
        a = act
        mode = pad or net_padding(mode)  # the layers below only need the padding
        enc = _channels([32, 64, 128, 256, 512, 512, 512], width_mult, levels)
        dec = _channels([16, 32, 64, 128, 256, 512, 512], width_mult, levels)
        self.encoder = nn.ModuleList()
        cin = 3
        for k, c in zip(self.KERNELS, enc, strict=False):
            self.encoder.append(nn.Sequential(conv(mode, cin, c, k, 2, a), conv(mode, c, c, k, 1, a)))
            cin = c
        self.upconv, self.iconv, self.disp = nn.ModuleList(), nn.ModuleList(), nn.ModuleDict()
        for lvl in reversed(range(levels)):  # decoder stage lvl outputs resolution 1 / 2**lvl
            self.upconv.append(upconv(mode, cin, dec[lvl], decoder, a))
            skip = enc[lvl - 1] if lvl > 0 else 0
            extra = 1 if lvl < N_SCALES - 1 else 0  # upsampled coarser disparity (SfMLearner)
            self.iconv.append(conv(mode, dec[lvl] + skip + extra, dec[lvl], 3, 1, a))
            if lvl < N_SCALES:
                self.disp[str(lvl)] = head = conv(mode, dec[lvl], 1, 3, act=None)
                nn.init.constant_(head[1].bias, self.init_logit)
            cin = dec[lvl]
        self.up = Upsample(mode)

    def forward(self, x: Tensor) -> list[Tensor]:
        _check_divisible(x, self.levels)
        feats = []
        h = (x - 0.5) / 0.5
        for stage in self.encoder:
            h = stage(h)
            feats.append(h)
        disps: dict[int, Tensor] = {}
        for i, lvl in enumerate(reversed(range(self.levels))):
            h = up(self.upconv[i], h)
            parts = [h]
            if lvl > 0:
                parts.append(feats[lvl - 1])
            if lvl < N_SCALES - 1:
                parts.append(self.up(disps[lvl + 1]))
            h = self.iconv[i](torch.cat(parts, 1))
            if lvl < N_SCALES:
                disps[lvl] = torch.sigmoid(self._centered(self.disp[str(lvl)](h)))
        return [disps[s] for s in range(N_SCALES)]

    def _centered(self, logit: Tensor) -> Tensor:
        """With ``center``, each panorama's mean logit is pinned to the initial one."""
        if not self.center:
            return logit
        per_image = logit.reshape(-1, 6 * logit[0].numel()) if self.mode == "cube" else logit.flatten(1)
        mean = per_image.mean(1).repeat_interleave(6 if self.mode == "cube" else 1)
        return logit - mean[:, None, None, None] + self.init_logit


class PoseNet(nn.Module):
    """SfMLearner's PoseExpNet: relative poses and explainability masks from a snippet.

    Args:
        mode: ``"cube"`` or ``"equi"``.
        n_src: number of source frames (snippet length - 1).
        width_mult, levels, pad: as for :class:`DispNet`.
        single_pose: cube mode only; concatenate the six faces' bottleneck features and
            predict one pose (the paper's "single pose" baseline) instead of one per face.
    Input target ``[N, 3, h, w]`` and sources ``[N, n_src, 3, h, w]`` in [0, 1].
    Output ``(pose, masks)``: pose vectors ``[N', n_src, 6]`` = (t metres, axis-angle
    radians) of T_src_tgt in each image's own camera frame (N' = N, or B = N/6 with
    ``single_pose``), and a list of ``N_SCALES`` sigmoid masks ``[N, n_src, h/2**s, w/2**s]``.
    """

    KERNELS = (7, 5, 3, 3, 3, 3, 3)

    def __init__(self, mode: Mode = "cube", n_src: int = 2, width_mult: float = 1.0, levels: int = 7, single_pose: bool = False, pad: Pad | None = None, decoder: str = "nearest_conv"):
        super().__init__()
        if not N_SCALES <= levels <= 7:
            raise ValueError(f"levels must be in [{N_SCALES}, 7], got {levels}")
        if single_pose and mode != "cube":
            raise ValueError("single_pose needs cube mode")
        self.mode, self.n_src, self.levels, self.single_pose = mode, n_src, levels, single_pose
        mode = pad or net_padding(mode)
        enc = _channels([16, 32, 64, 128, 256, 256, 256], width_mult, levels)
        self.encoder = nn.ModuleList()
        cin = 3 * (n_src + 1)
        for k, c in zip(self.KERNELS, enc, strict=False):
            self.encoder.append(conv(mode, cin, c, k, 2))
            cin = c
        self.pose_pred = nn.Conv2d(enc[-1] * (6 if single_pose else 1), 6 * n_src, 1)
        # explainability decoder from the 1/32 stage (or the bottleneck) up to full resolution
        self.mask_from = min(levels, 5) - 1
        dec = _channels([16, 32, 64, 128, 256], width_mult, 5)
        self.mask_up, self.mask_pred = nn.ModuleList(), nn.ModuleDict()
        cin = enc[self.mask_from]
        for lvl in reversed(range(self.mask_from + 1)):
            self.mask_up.append(upconv(mode, cin, dec[lvl], decoder))
            if lvl < N_SCALES:
                self.mask_pred[str(lvl)] = conv(mode, dec[lvl], n_src, 3, act=None)
            cin = dec[lvl]

    def forward(self, tgt: Tensor, src: Tensor) -> tuple[Tensor, list[Tensor]]:
        _check_divisible(tgt, self.levels)
        h = (torch.cat([tgt[:, None], src], 1).flatten(1, 2) - 0.5) / 0.5
        feats = []
        for stage in self.encoder:
            h = stage(h)
            feats.append(h)
        if self.single_pose:
            n, c, hh, ww = h.shape
            h = h.reshape(n // 6, 6 * c, hh, ww)
        pose = POSE_SCALE * self.pose_pred(h).mean((2, 3)).reshape(-1, self.n_src, 6)
        masks: dict[int, Tensor] = {}
        m = feats[self.mask_from]
        for i, lvl in enumerate(reversed(range(self.mask_from + 1))):
            m = up(self.mask_up[i], m)
            if lvl < N_SCALES:
                masks[lvl] = torch.sigmoid(self.mask_pred[str(lvl)](m))
        return pose, [masks[s] for s in range(N_SCALES)]


def _check_divisible(x: Tensor, levels: int) -> None:
    h, w = x.shape[-2:]
    if h % 2**levels or w % 2**levels:
        raise ValueError(f"input {h}x{w} is not divisible by 2**levels = {2**levels}")


def face_poses_to_panorama(face_vec: Tensor) -> Tensor:
    """The paper's pose-consistency map: per-face poses into the panorama (front-face) frame.

    A face camera sees panorama points as p_f = E_f^T p, so a motion (R_f, t_f) in face f's
    frame is (E_f R_f E_f^T, E_f t_f) in the panorama frame; for axis-angle r,
    log(E R E^T) = E r, so both parts rotate by E_f.

    Args:
        face_vec: [B, 6, ..., 6] per-face (t, axis-angle) in FACES order.
    Returns:
        [B, 6, ..., 6] the same poses in the panorama frame.
    """
    E = face_rotations(device=face_vec.device, dtype=face_vec.dtype)
    E = E.reshape(1, 6, *([1] * (face_vec.dim() - 3)), 3, 3)
    t, r = face_vec[..., :3], face_vec[..., 3:]
    return torch.cat([(E @ t[..., None])[..., 0], (E @ r[..., None])[..., 0]], -1)


class DepthPoseModel(nn.Module):
    """DispNet + PoseNet for one variant, on cubemaps or equirect images.

    Args:
        mode: ``"cube"`` (inputs [B, ..., 6, 3, w, w]) or ``"equi"`` ([B, ..., 3, H, W]).
        n_src, width_mult, levels, single_pose: see :class:`PoseNet` (``width_mult`` is
            DispNet's; ``pose_width_mult``, default the same, is PoseNet's).
        min_depth, max_depth: metres; depth = 1 / (a * disp + b) spans this range, and the
            untrained DispNet predicts their geometric mean (1.4 m for 0.1-20 m), not the
            0.2 m that sigmoid(0) would give.
        center_disp: pin the mean disparity logit (see :class:`DispNet`); for training
            without metric poses, where the depth scale is arbitrary anyway.
        equi_pad: equirect networks' padding, ``"zero"`` (the paper's EQUI) or ``"circular"``.
        act: DispNet's activation, ``"elu"`` or ``"relu"``.
        rotation: PoseNet's rotation output, ``"axis_angle"`` or SfMLearner's ``"euler"``
            (converted to axis-angle before anything else uses it).
        init_disp: start DispNet at the geometric mean depth (False: sigmoid(0)).
        decoder: both decoders' upsampling, see :func:`upconv`.
    """

    def __init__(self, mode: Mode = "cube", n_src: int = 2, width_mult: float = 1.0, levels: int = 7, single_pose: bool = False, min_depth: float = 0.1, max_depth: float = 20.0, pose_width_mult: float | None = None, center_disp: bool = False, equi_pad: Pad = "zero", act: str = "elu", rotation: str = "axis_angle", init_disp: bool = True, decoder: str = "nearest_conv"):
        super().__init__()
        if rotation not in ("axis_angle", "euler"):
            raise ValueError(f"rotation must be 'axis_angle' or 'euler', got {rotation!r}")
        self.mode, self.n_src, self.rotation = mode, n_src, rotation
        self.min_depth, self.max_depth = min_depth, max_depth
        lo, hi = 1 / max_depth, 1 / min_depth
        disp0 = (1 / math.sqrt(min_depth * max_depth) - lo) / (hi - lo) if init_disp else 0.5
        pad = net_padding(mode, equi_pad)
        self.dispnet = DispNet(mode, width_mult, levels, disp0, center_disp, pad, act, decoder)
        self.posenet = PoseNet(mode, n_src, width_mult if pose_width_mult is None else pose_width_mult, levels, single_pose, pad, decoder)

    def disp_to_depth(self, disp: Tensor) -> Tensor:
        """Sigmoid disparity -> range depth in metres, in [min_depth, max_depth]."""
        lo, hi = 1 / self.max_depth, 1 / self.min_depth
        return 1 / (lo + (hi - lo) * disp)

    def _flat(self, x: Tensor) -> Tensor:
        return x.flatten(0, 1) if self.mode == "cube" else x

    def _unflat(self, x: Tensor, b: int) -> Tensor:
        return x.reshape(b, 6, *x.shape[1:]) if self.mode == "cube" else x

    def depth(self, tgt: Tensor) -> list[Tensor]:
        """Disparities at 4 scales, each shaped like ``tgt`` with 1 channel ([B, 6, 1, w, w] or [B, 1, H, W])."""
        b = tgt.shape[0]
        return [self._unflat(d, b) for d in self.dispnet(self._flat(tgt))]

    def pose(self, tgt: Tensor, src: Tensor) -> dict[str, Tensor | list[Tensor] | None]:
        """Relative poses and masks.

        Args:
            tgt: [B, 6, 3, w, w] or [B, 3, H, W]. src: [B, n_src, 6, 3, w, w] or [B, n_src, 3, H, W].
        Returns:
            ``{"pose_vec": [B, n_src, 6], "pose": T_src_tgt [B, n_src, 4, 4] in the panorama
            frame (the mean of the face poses), "face_pose_vec": [B, 6, n_src, 6] per-face
            poses mapped to the panorama frame and "face_pose": their T_src_tgt
            [B, n_src, 6, 4, 4] (both None unless one pose per face), "masks": list of
            [B, 6, n_src, w_s, w_s] or [B, n_src, H_s, W_s]}``.
        """
        b = tgt.shape[0]
        if self.mode == "cube":
            src = src.transpose(1, 2).flatten(0, 1)  # [B*6, n_src, 3, w, w]
        vec, masks = self.posenet(self._flat(tgt), src)
        if self.rotation == "euler":
            vec = torch.cat([vec[..., :3], matrix_to_axis_angle(euler_to_matrix(vec[..., 3:]))], -1)
        face_vec = face_pose = None
        if self.mode == "cube" and not self.posenet.single_pose:
            face_vec = face_poses_to_panorama(vec.reshape(b, 6, self.n_src, 6))
            face_pose = pose_vec_to_matrix(face_vec.transpose(1, 2))
            vec = face_vec.mean(1)
        return {"pose_vec": vec, "pose": pose_vec_to_matrix(vec), "face_pose_vec": face_vec, "face_pose": face_pose, "masks": [self._unflat(m, b) for m in masks]}
