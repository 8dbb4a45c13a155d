"""Training configuration: one validated pydantic object, loaded from TOML.

A config is a packaged name (``full``, ``ablations/l1``: ``panosuncg/configs/<name>.toml``)
or a TOML path, read by :mod:`panosuncg.config` (strict types, ``extends``, one error
format). Example (``panosuncg/configs/full.toml``)::

    variant = "full"
    dataset = "data/small"
    height = 128
    [lambdas]
    pose = 0.1
"""

from __future__ import annotations

import os
from typing import Literal

from pydantic import Field, model_validator

from panosuncg.config import ConfigModel, load
from panosuncg.presets import TRAINING

Variant = Literal["full", "no_pose_consistency", "single_pose", "equi", "equi_circular", "pose_gt", "noisy_pose_gt"]
VARIANTS: tuple[str, ...] = Variant.__args__


class Lambdas(ConfigModel):
    """Loss weights (the paper's section 5.1 defaults)."""

    pose: float = Field(0.1, ge=0, description="pose-consistency weight lambda_pose")
    sm: float = Field(0.04, ge=0, description="second-order smoothness weight lambda_sm")
    exp: float = Field(0.3, ge=0, description="explainability weight lambda_exp (0 disables the masks)")


class Incremental(ConfigModel):
    """The paper's incremental training: start small, double the data when the loss is low."""

    enabled: bool = True
    start_batches: int = Field(4, ge=1, description="initial training subset, in batches")
    gamma: float = Field(0.16, gt=0, description="initial threshold on an epoch's mean loss")
    gamma_factor: float = Field(1.2, gt=0, description="threshold multiplier at each doubling")
    stall_steps: int = Field(
        2000, ge=0, description="also double after this many steps without doubling (0: never); not in the paper"
    )


class TrainConfig(ConfigModel):
    """Everything that determines a training run (units: metres, pixels, seconds)."""

    variant: Variant = "full"
    dataset: str = Field(description='dataset root (a built dataset), or "synthetic" for the analytic box rooms')
    height: int = Field(128, ge=16, description="network input equirect height H; cube faces are H/2")
    snippet: int = Field(3, ge=2, description="frames per training snippet (odd); target in the middle")
    stride: int = Field(1, ge=1, description="frame step between snippet frames (larger = more parallax)")
    width_mult: float = Field(0.5, gt=0, le=2, description="DispNet channel multiplier (1 = SfMLearner's widths)")
    pose_width_mult: float | None = Field(
        None, gt=0, le=2, description="PoseNet channel multiplier (None: width_mult); narrow PoseNets learn motion far slower"
    )
    levels: int = Field(5, ge=4, le=7, description="stride-2 stages; faces must be divisible by 2**levels")
    batch_size: int = Field(4, ge=1)
    lr: float = Field(6e-4, gt=0)
    betas: tuple[float, float] = (0.9, 0.999)
    lambdas: Lambdas = Lambdas()
    min_depth: float = Field(0.1, gt=0, description="metres")
    max_depth: float = Field(20.0, gt=0, description="metres")
    max_steps: int = Field(20000, ge=1)
    max_minutes: float | None = Field(None, gt=0, description="wall-clock budget for this invocation")
    incremental: Incremental = Incremental()
    ssim: bool = Field(False, description="extra: 0.85 SSIM + 0.15 L1 photometric error")
    min_reproj: bool = Field(False, description="extra: per-pixel minimum over sources")
    automask: bool = Field(False, description="extra: ignore pixels that the un-warped source explains")
    full_res: bool = Field(False, description="extra: warp every scale at the input resolution (upsampled disparity)")
    pose_warmup_steps: int = Field(
        0, ge=0, description="train only PoseNet for this many steps (DispNet frozen at its flat initial map)"
    )
    sm_ramp_steps: int = Field(
        0, ge=0, description="lambda_sm is 0 during the pose warm-up, then grows linearly to its value over this many steps"
    )
    depth_norm: bool = Field(True, description="warp with mean-normalised depth when poses are predicted (fixes the scale)")
    center: bool = Field(True, description="pin DispNet's mean logit when the depth scale is free (needs depth_norm); not in the paper")
    init_disp: bool = Field(True, description="DispNet starts at the geometric mean depth (False: sigmoid(0)); not in the paper")
    activation: Literal["elu", "relu"] = Field("elu", description="DispNet's activation (SfMLearner: relu)")
    decoder: Literal["nearest_conv", "deconv"] = Field(
        "nearest_conv", description="decoder upsampling: nearest + padded conv, or SfMLearner's transposed conv"
    )
    rotation: Literal["axis_angle", "euler"] = Field("axis_angle", description="PoseNet's rotation parameters (SfMLearner: euler)")
    fb_average: bool = Field(True, description="prediction: average each pair's forward and inverted backward pose")
    channels_last: bool = Field(True, description="keep activations channels-last (faster convolutions and cube padding on CPU)")
    amp: bool = Field(False, description="mixed precision (bfloat16 autocast) on CUDA; ignored on CPU")
    threads: int | None = Field(None, ge=1, description="torch intra-op threads (None: torch's default)")
    noise_scale: float | None = Field(
        None, ge=0, description="noisy_pose_gt: recompute the noisy chain at this bias scale (None: poses_noisy.txt as built)"
    )
    val_every: int = Field(0, ge=0, description="steps between validation passes on the val split (0: none)")
    val_items: int = Field(64, ge=1, description="validation snippets per pass (a fixed, evenly spaced subset)")
    seed: int = 0
    num_workers: int = Field(0, ge=0)
    cache: bool = Field(True, description="keep decoded training items in memory")
    synthetic_scenes: int = Field(8, ge=1, description='rooms when dataset = "synthetic"')
    log_every: int = Field(10, ge=1, description="steps between CSV/TensorBoard rows")
    ckpt_every: int = Field(500, ge=1, description="steps between checkpoints")
    device: str = Field("auto", description='"auto" (CUDA when present), "cpu" or "cuda"')
    out_dir: str = "runs/full"

    @model_validator(mode="after")
    def _check(self) -> TrainConfig:
        if self.snippet % 2 == 0:
            raise ValueError(f"snippet must be odd, got {self.snippet}")
        if self.height % 2 or (self.height // 2) % 2**self.levels:
            raise ValueError(f"height/2 = {self.height / 2} must be divisible by 2**levels = {2**self.levels}")
        if self.min_depth >= self.max_depth:
            raise ValueError("min_depth must be below max_depth")
        return self

    @property
    def mode(self) -> str:
        """Network layout: ``"equi"`` for the EQUI baselines, else ``"cube"``."""
        return "equi" if self.variant in ("equi", "equi_circular") else "cube"

    @property
    def equi_pad(self) -> str:
        """Equirect networks' padding: the paper's zeros, or circular for ``equi_circular``."""
        return "circular" if self.variant == "equi_circular" else "zero"

    @property
    def face_warp(self) -> bool:
        """Warp each target face with its own face's motion (the paper's "w/o L_pose")."""
        return self.variant == "no_pose_consistency"

    @property
    def uses_gt_pose(self) -> bool:
        """Whether the warp uses (noisy) ground-truth poses, which fix a metric depth scale."""
        return self.variant in ("pose_gt", "noisy_pose_gt")

    @property
    def center_disp(self) -> bool:
        """Pin DispNet's mean logit: on whenever the depth scale is free (``depth_norm``, predicted poses)."""
        return self.center and self.depth_norm and not self.uses_gt_pose

    @property
    def lambda_pose(self) -> float:
        return 0.0 if self.variant == "no_pose_consistency" else self.lambdas.pose


def load_config(path: str | os.PathLike, **overrides) -> TrainConfig:
    """Read a TOML training config (a path, or the name of a packaged config such as ``"full"``).

    A config may start from another with ``extends = "full"`` (a packaged name or a
    path relative to it). ``overrides`` (None values ignored) replace top-level keys.
    Raises PanosuncgError ``<file>: <key>: <problem>``.
    """
    given = {k: v for k, v in overrides.items() if v is not None}
    return load(TrainConfig, path, TRAINING, prepare=lambda data: {**data, **given})


def dump_config(cfg: TrainConfig) -> str:
    """TOML text of ``cfg`` that :func:`load_config` reads back to an equal config."""
    data = cfg.model_dump(mode="json")
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif v is not None:
            lines.append(f"{k} = {_toml_value(v)}")
    for name, table in tables:
        lines.append(f"\n[{name}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items() if v is not None]
    return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)
