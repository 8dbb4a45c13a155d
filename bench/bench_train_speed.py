"""Training-step speed of the cube baseline against an SfMLearner-style pinhole step.

Both steps are a full optimisation step (both networks forward, the multi-scale objective,
backward, Adam) on random images of the same number of pixels: the cube step on B
cubemaps of six (H/2)^2 faces (the `full` config: SSIM + L1, explainability, smoothness,
pose consistency, cube padding everywhere), the pinhole step on B images of
(3H/4) x (2H) pixels with zero-padded DispNet/PoseNet of the same widths, a pinhole
warp (90-degree horizontal field of view) and the same loss terms. Each configuration
runs ``--steps`` steps per round, rounds alternate the configurations (the machine may be
shared), and the median round gives steps/s, CPU-s per step (process time, less
sensitive to other load) and s per epoch of the `paper` preset's training split.

Configurations: ``nchw`` (activations in torch's default layout: the code before the
channels-last change) and ``channels_last`` (the trainer's default now), for the cube
and the pinhole step alike; optionally ``--compile`` adds torch.compile'd variants.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_train_speed.py --height 64 --rounds 5
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import torch
import torch.nn.functional as F

sys.path.insert(0, str(Path(__file__).parent))
from machine import machine_info  # noqa: E402
from record import write_record  # noqa: E402

from panosuncg.geometry import pose_vec_to_matrix  # noqa: E402
from panosuncg.models.losses import (  # noqa: E402
    compute_losses,
    explainability_loss,
    photometric_error,
    smoothness_loss,
)
from panosuncg.models.networks import DepthPoseModel, DispNet, PoseNet  # noqa: E402
from panosuncg.models.options import load_config  # noqa: E402
from panosuncg.models.trainer import build_model, loss_weights  # noqa: E402


class PinholeModel(torch.nn.Module):
    """SfMLearner-style DispNet + PoseNet on pinhole images (zero padding), same widths as ``cfg``."""

    def __init__(self, cfg):
        super().__init__()
        ref = DepthPoseModel("equi", cfg.snippet - 1, min_depth=cfg.min_depth, max_depth=cfg.max_depth)
        self.disp_to_depth = ref.disp_to_depth
        self.dispnet = DispNet("equi", cfg.width_mult, cfg.levels, pad="zero", act=cfg.activation)
        self.posenet = PoseNet("equi", cfg.snippet - 1, cfg.pose_width_mult or cfg.width_mult, cfg.levels, pad="zero")


def pinhole_warp(src: torch.Tensor, depth: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
    """Sample src [N, C, h, w] at the target's pixels moved by T [N, 4, 4] with z-depth [N, 1, h, w]."""
    n, _, h, w = depth.shape
    f = w / 2  # 90-degree horizontal field of view
    v, u = torch.meshgrid(torch.arange(h, dtype=depth.dtype) + 0.5, torch.arange(w, dtype=depth.dtype) + 0.5, indexing="ij")
    rays = torch.stack([(u - w / 2) / f, (v - h / 2) / f, torch.ones_like(u)], -1)  # [h, w, 3]
    p = rays * depth[:, 0, :, :, None]
    q = p.reshape(n, -1, 3) @ T[:, :3, :3].transpose(1, 2) + T[:, None, :3, 3]
    z = q[..., 2:].clamp_min(1e-3)
    px, py = q[..., 0:1] / z * f + w / 2, q[..., 1:2] / z * f + h / 2
    grid = torch.cat([px / w * 2 - 1, py / h * 2 - 1], -1).reshape(n, h, w, 2)
    return F.grid_sample(src, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


def pinhole_losses(model: PinholeModel, rgb: torch.Tensor, cfg) -> torch.Tensor:
    """SfMLearner's objective on a snippet [B, S, 3, h, w] (target in the middle)."""
    b, s_len = rgb.shape[:2]
    t = s_len // 2
    src_idx = [i for i in range(s_len) if i != t]
    tgt, src = rgb[:, t], rgb[:, src_idx]
    disps = model.dispnet(tgt)
    vec, masks = model.posenet(tgt, src)
    T = pose_vec_to_matrix(vec).flatten(0, 1)
    n_src = len(src_idx)
    rec = []
    for s, disp in enumerate(disps):
        k = 2**s
        tgt_s = F.avg_pool2d(tgt, k) if k > 1 else tgt
        src_s = F.avg_pool2d(src.flatten(0, 1), k) if k > 1 else src.flatten(0, 1)
        depth = model.disp_to_depth(disp)
        depth = (depth / depth.mean((1, 2, 3), keepdim=True)).repeat_interleave(n_src, 0)
        warped = pinhole_warp(src_s, depth, T)
        err = photometric_error(warped, tgt_s.repeat_interleave(n_src, 0), "zero", cfg.ssim)
        err = err.reshape(b, n_src, *err.shape[1:])[:, :, 0]
        rec.append((err * masks[s]).mean())
    sm = torch.stack([smoothness_loss(d, "zero") / 2**s for s, d in enumerate(disps)]).mean()
    return torch.stack(rec).mean() + cfg.lambdas.sm * sm + cfg.lambdas.exp * explainability_loss(masks)


def make_step(kind: str, cfg, batch: int, layout: str, compiled: bool):
    """A closure running one optimisation step of ``kind`` ("cube" or "pinhole")."""
    torch.manual_seed(0)
    h = cfg.height
    if kind == "cube":
        model = build_model(cfg)
        rgb = torch.rand(batch, cfg.snippet, 6, 3, h // 2, h // 2)
        weights = loss_weights(cfg)
        fn = lambda: compute_losses(model, rgb, weights)["loss"]  # noqa: E731
    else:
        model = PinholeModel(cfg)
        rgb = torch.rand(batch, cfg.snippet, 3, 3 * h // 4, 2 * h)  # 6 (h/2)^2 pixels, like the cube
        fn = lambda: pinhole_losses(model, rgb, cfg)  # noqa: E731
    if layout == "channels_last":
        model = model.to(memory_format=torch.channels_last)
    if compiled:
        fn = torch.compile(fn)
    opt = torch.optim.Adam(model.parameters(), lr=1e-5)

    def step() -> None:
        loss = fn()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    return step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="full", help="training config (sizes, loss switches)")
    ap.add_argument("--height", type=int, default=None, help="network input height (default: the config's)")
    ap.add_argument("--batch-size", type=int, default=None)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=3, help="steps per configuration and round")
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    ap.add_argument("--compile", action="store_true", help="also time torch.compile'd steps (slow to compile)")
    ap.add_argument("--preset", default="paper", help="build preset whose training split defines an epoch")
    ap.add_argument("--name", default=None, help="record name (default train_speed_CONFIG)")
    ap.add_argument("--out", type=Path, default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    over = {k: v for k, v in (("height", args.height), ("batch_size", args.batch_size)) if v}
    cfg = load_config(args.config, dataset="synthetic", **over)
    from panosuncg.dataset.config import load_build_config

    bc = load_build_config(args.preset)
    frames = bc.trajectory_config().frames
    epoch_snippets = bc.splits.train * bc.trajectories.count * max(0, frames - (cfg.snippet - 1) * cfg.stride)
    configs = [(k, lay, False) for lay in ("nchw", "channels_last") for k in ("cube", "pinhole")]
    if args.compile:
        configs += [(k, "channels_last", True) for k in ("cube", "pinhole")]
    steps, compile_s = {}, {}
    for c in configs:
        steps[c] = make_step(c[0], cfg, cfg.batch_size, c[1], c[2])
        t0 = time.perf_counter()
        steps[c]()  # warm-up (and compilation)
        compile_s[c] = time.perf_counter() - t0
    wall = {c: [] for c in configs}
    cpu = {c: [] for c in configs}
    for _ in range(args.rounds):
        for c in configs:
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(args.steps):
                steps[c]()
            wall[c].append((time.perf_counter() - t0) / args.steps)
            cpu[c].append((time.process_time() - c0) / args.steps)
    rows = {}
    for c in configs:
        name = f"{c[0]}/{c[1]}" + ("/compiled" if c[2] else "")
        s = statistics.median(wall[c])
        rows[name] = {"s_per_step": s, "steps_per_s": 1 / s, "cpu_s_per_step": statistics.median(cpu[c]),
                      "s_per_epoch": s * epoch_snippets / cfg.batch_size, "first_step_s": compile_s[c], "rounds_s": wall[c]}
    ratio = {lay: rows[f"cube/{lay}"]["s_per_step"] / rows[f"pinhole/{lay}"]["s_per_step"] for lay in ("nchw", "channels_last")}
    cpu_ratio = {lay: rows[f"cube/{lay}"]["cpu_s_per_step"] / rows[f"pinhole/{lay}"]["cpu_s_per_step"] for lay in ("nchw", "channels_last")}
    machine = {**machine_info(), "torch_threads": torch.get_num_threads()}
    write_record(
        args.name or f"train_speed_{args.config}", path=args.out, machine=machine,
        parameters={"config": args.config, "height": cfg.height, "batch_size": cfg.batch_size, "width_mult": cfg.width_mult,
                    "pose_width_mult": cfg.pose_width_mult, "levels": cfg.levels, "ssim": cfg.ssim, "rounds": args.rounds,
                    "steps": args.steps, "threads": args.threads, "cube_pixels": 6 * (cfg.height // 2) ** 2,
                    "pinhole_size": [3 * cfg.height // 4, 2 * cfg.height], "epoch_snippets": epoch_snippets,
                    "preset": args.preset},
        what=f"Training step time of the cubemap `{args.config}` model against an SfMLearner-style pinhole model on the "
             f"same pixels ({cfg.height}x{2 * cfg.height}, batch {cfg.batch_size})",
        figures={"cube_nchw_s_per_step": (rows["cube/nchw"]["s_per_step"], "s"),
                 "pinhole_nchw_s_per_step": (rows["pinhole/nchw"]["s_per_step"], "s"),
                 "cube_channels_last_s_per_step": (rows["cube/channels_last"]["s_per_step"], "s"),
                 "cube_channels_last_steps_per_s": (rows["cube/channels_last"]["steps_per_s"], "steps/s"),
                 "cube_channels_last_s_per_epoch": (rows["cube/channels_last"]["s_per_epoch"], "s"),
                 "pinhole_nchw_steps_per_s": (rows["pinhole/nchw"]["steps_per_s"], "steps/s"),
                 **{f"{k.replace('/', '_')}_cpu_s_per_step": (rows[k]["cpu_s_per_step"], "s")
                    for k in ("cube/nchw", "cube/channels_last", "pinhole/nchw")},
                 "cube_over_pinhole_wall": (ratio["channels_last"], "x"),
                 "channels_last_speedup_cube": (rows["cube/nchw"]["s_per_step"] / rows["cube/channels_last"]["s_per_step"],
                                                "x")},
        data={"results": rows, "cube_over_pinhole_wall": ratio, "cube_over_pinhole_cpu": cpu_ratio,
              "speedup_channels_last_cube_wall": rows["cube/nchw"]["s_per_step"] / rows["cube/channels_last"]["s_per_step"],
              "speedup_channels_last_cube_cpu": rows["cube/nchw"]["cpu_s_per_step"]
              / rows["cube/channels_last"]["cpu_s_per_step"]})
    for name, r in rows.items():
        print(f"{name:28s} {r['steps_per_s']:6.2f} steps/s  {r['cpu_s_per_step']:.3f} CPU-s/step  {r['s_per_epoch'] / 60:6.1f} min/epoch")
    print("cube / pinhole (wall):", {k: round(v, 2) for k, v in ratio.items()}, " (CPU):", {k: round(v, 2) for k, v in cpu_ratio.items()})


if __name__ == "__main__":
    main()
