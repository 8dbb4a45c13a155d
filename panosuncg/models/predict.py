"""Prediction: a trained (or the shipped) model -> a submission (SPEC section 6).

For every trajectory of a split, depth is predicted for every frame (cubemap prediction
converted back to an equirect at the ground-truth resolution). Poses are predicted as
the model was trained: for frame pairs ``stride`` apart (the training snippet's spacing
s). Each such pose is the mean of the forward estimate (target j, source j+s) and the
inverted backward one (target j+s, source j) (``fb_average``). A consecutive pose
T_{k+1,k} is the s-th root of those s-frame motions under constant velocity,
exp(log(T_{j+s,j}) / s) in se(3), averaged over every window j..j+s that contains the
interval k..k+1; ``poses.txt`` chains them from the identity. With s = 1 this is the
plain forward/backward mean of each consecutive pair.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from importlib import resources
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import atomic_path, read_json, read_png, write_json
from panosuncg.geometry import (
    cube_to_equi,
    equi_to_cube,
    invert_pose,
    matrix_to_pose_vec,
    pose_vec_to_matrix,
    se3_exp,
    se3_log,
    write_tum,
)
from panosuncg.models.networks import DepthPoseModel
from panosuncg.models.options import TrainConfig, load_config
from panosuncg.models.trainer import CHECKPOINT, build_model, resolve_device

SHIPPED = "full"


def shipped_weights() -> Path:
    """Path of the packaged ``full`` model's weights (``panosuncg/weights/full.safetensors``)."""
    return Path(str(resources.files("panosuncg") / "weights" / f"{SHIPPED}.safetensors"))


def load_model(checkpoint: str | os.PathLike | None = None, device: str = "auto") -> tuple[DepthPoseModel, TrainConfig]:
    """Load networks and their config, in eval mode.

    Args:
        checkpoint: a run directory (its ``model.safetensors`` or ``checkpoint.pt``), a
            ``.safetensors`` file with its config as the ``.toml`` of the same stem beside
            it, or a trainer ``checkpoint.pt``; None loads the shipped weights.
    """
    path = Path(checkpoint) if checkpoint is not None else shipped_weights()
    if path.is_dir():
        path = path / "model.safetensors" if (path / "model.safetensors").is_file() else path / CHECKPOINT
    if not path.is_file():
        raise PanosuncgError("checkpoint not found" + ("" if checkpoint else " (no shipped weights in this install)"), path)
    dev = resolve_device(device)
    if path.suffix == ".safetensors":
        from safetensors.torch import load_file

        cfg = load_config(path.with_suffix(".toml"))
        try:
            state = load_file(str(path))
        except Exception as exc:  # safetensors raises its own error types
            raise PanosuncgError(f"unreadable weights ({exc})", path) from None
    else:
        try:
            blob = torch.load(path, map_location="cpu", weights_only=True)
            cfg, state = TrainConfig(**blob["config"]), blob["model"]
        except Exception as exc:  # torch.load / pickle restrictions raise many types
            raise PanosuncgError(f"unreadable checkpoint ({exc})", path) from None
    model = build_model(cfg)
    try:
        model.load_state_dict(state)
    except RuntimeError as exc:
        raise PanosuncgError(f"weights do not match the config's networks ({str(exc).splitlines()[0]})", path) from None
    return model.to(dev).eval(), cfg


def prepare_rgb(rgb: Tensor, cfg: TrainConfig) -> Tensor:
    """Equirect RGB [N, 3, H, W] in [0, 1] -> network input at ``cfg.height``.

    Returns:
        cube mode [N, 6, 3, h/2, h/2]; equi mode [N, 3, h, 2h].
    """
    from panosuncg.dataset import resize_image  # the training data's resize, so inputs match

    rgb = resize_image(rgb, cfg.height)
    return equi_to_cube(rgb) if cfg.mode == "cube" else rgb


@torch.no_grad()
def predict_depth(model: DepthPoseModel, net_in: Tensor, height: int, width: int) -> Tensor:
    """Range depth (relative scale) [N, H, W] at the requested equirect resolution."""
    depth = model.disp_to_depth(model.depth(net_in)[0])
    if model.mode == "cube":
        return cube_to_equi(depth, height, width, mode="bilinear")[:, 0]
    return F.interpolate(depth, size=(height, width), mode="bilinear", align_corners=False)[:, 0]


@torch.no_grad()
def predict_stride_poses(model: DepthPoseModel, net_in: Tensor, snippet: int, stride: int = 1, fb_average: bool = True, batch_size: int = 16) -> Tensor:
    """Relative poses T_{j+s, j} (frame j's camera into frame j+s's), s = ``stride``.

    Each frame is the target of a snippet of neighbours ``stride`` apart (clamped at the
    trajectory ends), as in training.

    Args:
        net_in: all frames of one trajectory, [N, ...] network input, N > stride.
    Returns:
        [N - s, 4, 4] float64.
    """
    n, half = len(net_in), snippet // 2
    offsets = [(k - half) * stride for k in range(snippet) if k != half]
    idx = (torch.arange(n)[:, None] + torch.tensor(offsets)[None]).clamp(0, n - 1)
    T = torch.cat([model.pose(net_in[c], net_in[idx[c]])["pose"].double() for c in torch.arange(n).split(batch_size)])
    forward = T[:-stride, offsets.index(stride)]  # target j, source j+s
    if not fb_average:
        return forward
    backward = invert_pose(T[stride:, offsets.index(-stride)])  # target j+s, source j, inverted
    return pose_vec_to_matrix((matrix_to_pose_vec(forward) + matrix_to_pose_vec(backward)) / 2)


def consecutive_from_stride(T_stride: Tensor, stride: int) -> Tensor:
    """Consecutive motions T_{k+1,k} [N-1, 4, 4] from s-frame motions T_{j+s,j} [N-s, 4, 4].

    Constant velocity within a window: T_{k+1,k} = exp(log(T_{j+s,j}) / s) in se(3), the
    mean twist over all windows j (max(0, k-s+1) <= j <= min(k, N-1-s)) that contain k.
    """
    if stride == 1:
        return T_stride
    m = len(T_stride)
    n = m + stride
    xi = se3_log(T_stride) / stride  # [m, 6]
    k, j = torch.arange(n - 1)[:, None], torch.arange(m)[None]
    member = ((j <= k) & (j > k - stride)).to(xi.dtype)  # [n-1, m]
    return se3_exp(member @ xi / member.sum(1, keepdim=True))


@torch.no_grad()
def predict_pair_poses(model: DepthPoseModel, net_in: Tensor, snippet: int, stride: int = 1, fb_average: bool = True, batch_size: int = 16) -> Tensor:
    """Relative poses T_{i+1, i} (frame i's camera into frame i+1's) of consecutive frames,
    predicted at ``stride`` (the training stride; shortened to N-1 for shorter trajectories).

    Args:
        net_in: all frames of one trajectory, [N, ...] network input, N >= 2.
    Returns:
        [N-1, 4, 4] float64.
    """
    s = max(1, min(stride, len(net_in) - 1))
    return consecutive_from_stride(predict_stride_poses(model, net_in, snippet, s, fb_average, batch_size), s)


def chain_poses(rel: np.ndarray) -> np.ndarray:
    """T_wc [N, 4, 4] from T_{i+1, i} [N-1, 4, 4], starting at the identity."""
    T = [np.eye(4)]
    for r in rel:
        T.append(T[-1] @ np.linalg.inv(r))
    return np.stack(T)


def _split_trajectories(dataset: Path, split: str) -> list[tuple[str, dict]]:
    manifest = read_json(dataset / "dataset.json")
    for key in ("splits", "trajectories"):
        if key not in manifest:
            raise PanosuncgError(f"manifest lacks {key!r}", dataset / "dataset.json")
    if split not in manifest["splits"]:
        raise PanosuncgError(f"no split {split!r} (have {sorted(manifest['splits'])})", dataset / "dataset.json")
    scenes = set(manifest["splits"][split])
    trajs = [(k, v) for k, v in sorted(manifest["trajectories"].items()) if k.split("/")[0] in scenes]
    if not trajs:
        raise PanosuncgError(f"split {split!r} has no trajectories", dataset / "dataset.json")
    return trajs


def _read_rgb(tdir: Path, frames: int) -> Tensor:
    imgs = [read_png(tdir / "rgb" / f"{f:06d}.png") for f in range(frames)]
    return torch.from_numpy(np.stack(imgs)).permute(0, 3, 1, 2).float() / 255


def predict_dataset(
    dataset: str | os.PathLike,
    out: str | os.PathLike,
    checkpoint: str | os.PathLike | None = None,
    split: str = "test",
    device: str = "auto",
    batch_size: int = 16,
    progress: bool = True,
    fb_average: bool | None = None,
) -> Path:
    """Write a submission for ``split`` of ``dataset`` to ``out`` (a new directory, or a ``.zip``).

    ``fb_average`` (None: the model config's) overrides forward/backward pose averaging.

    Returns:
        ``out``. Raises PanosuncgError if ``out`` exists and is not empty.
    """
    from tqdm import tqdm

    dataset, out = Path(dataset), Path(out)
    if out.exists() and (out.is_file() or any(out.iterdir())):
        raise PanosuncgError("submission output already exists and is not empty", out)
    model, cfg = load_model(checkpoint, device)
    dev = next(model.parameters()).device
    trajs = _split_trajectories(dataset, split)
    as_zip = out.suffix == ".zip"
    root = Path(tempfile.mkdtemp(prefix=".submission.", dir=out.parent if out.parent.exists() else None)) if as_zip else out
    try:
        root.mkdir(parents=True, exist_ok=True)
        write_json(root / "meta.json", {
            "method": f"panosuncg-baseline/{cfg.variant}",
            "depth_scale": "relative",
            "variant": cfg.variant,
            "network_height": cfg.height,
            "pose_stride": cfg.stride,
            "checkpoint": str(checkpoint) if checkpoint else f"shipped:{SHIPPED}",
        })
        for key, info in tqdm(trajs, disable=not progress, unit="traj", desc="predict"):
            if info.get("camera", "equirect") != "equirect":
                raise PanosuncgError(f"{key}: camera {info['camera']!r} is not supported (equirect only)", dataset)
            tdir = dataset / key
            n, h, w = int(info["frames"]), int(info["height"]), int(info["width"])
            net_in = torch.cat([prepare_rgb(chunk, cfg) for chunk in _read_rgb(tdir, n).split(batch_size)]).to(dev)
            for start in range(0, n, batch_size):
                depth = predict_depth(model, net_in[start : start + batch_size], h, w).cpu().numpy().astype(np.float32)
                for f, d in enumerate(depth, start):
                    with atomic_path(root / key / "depth" / f"{f:06d}.npy") as tmp:
                        np.save(tmp, d, allow_pickle=False)
            if n >= 2:
                fb = cfg.fb_average if fb_average is None else fb_average
                rel = predict_pair_poses(model, net_in, cfg.snippet, cfg.stride, fb, batch_size)
                fps = float(read_json(tdir / "trajectory.json").get("fps", 5.0)) if (tdir / "trajectory.json").is_file() else 5.0
                write_tum(root / key / "poses.txt", np.arange(n) / fps, chain_poses(rel.cpu().numpy()), header=f"predicted by panosuncg-baseline/{cfg.variant}")
        if as_zip:
            with atomic_path(out) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
                for p in sorted(root.rglob("*")):
                    if p.is_file():
                        z.write(p, p.relative_to(root).as_posix())
    finally:
        if as_zip:
            shutil.rmtree(root, ignore_errors=True)
    return out
