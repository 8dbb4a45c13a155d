"""The paper's speed figure: depth-inference frames per second, cubemap vs EQUI, vs resolution.

The cubemap pipeline is timed end to end as in the paper: equirect RGB -> cube faces
(Phi), DispNet on the six faces (cube padding), disparity -> depth, cube depth ->
equirect (Phi^-1). The EQUI pipeline runs the same DispNet on the equirect image.

    .venv/bin/python bench/bench_models.py                       # CPU, paper-size DispNet
    .venv/bin/python bench/bench_models.py --device cuda --heights 128 256 512 1024

Writes bench/models_speed_<device>.png and prints a Markdown table; writes a record
(bench/record.py) in bench/results/.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
from pathlib import Path

import torch
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)

from panosuncg.geometry import cube_to_equi, equi_to_cube
from panosuncg.models.networks import DepthPoseModel


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize()


def time_call(fn, device: torch.device, repeats: int, min_seconds: float) -> float:
    """Median wall time of ``fn()`` in seconds (one warm-up call first)."""
    fn()
    _sync(device)
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < repeats or (time.perf_counter() - start < min_seconds and len(times) < 50):
        t0 = time.perf_counter()
        fn()
        _sync(device)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def cube_pipeline(net: DepthPoseModel, rgb: torch.Tensor) -> torch.Tensor:
    """Equirect RGB [1, 3, H, 2H] -> cube faces -> DispNet -> depth -> equirect depth [1, 1, H, 2H]."""
    h = rgb.shape[-2]
    depth = net.disp_to_depth(net.depth(equi_to_cube(rgb, h // 2))[0])
    return cube_to_equi(depth, h, 2 * h)


def equi_pipeline(net: DepthPoseModel, rgb: torch.Tensor) -> torch.Tensor:
    """Equirect RGB -> DispNet on the equirect image -> depth [1, 1, H, 2H]."""
    return net.disp_to_depth(net.depth(rgb)[0])


def conversions(rgb: torch.Tensor, depth_cube: torch.Tensor) -> None:
    """Only the two conversions of the cubemap pipeline (Phi on RGB, Phi^-1 on depth)."""
    h = rgb.shape[-2]
    equi_to_cube(rgb, h // 2)
    cube_to_equi(depth_cube, h, 2 * h)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--heights", type=int, nargs="+", default=[128, 256, 512, 1024])
    ap.add_argument("--width-mult", type=float, default=1.0, help="1.0 = SfMLearner's DispNet widths (paper size)")
    ap.add_argument("--levels", type=int, default=6, help="stride-2 stages (faces must be divisible by 2**levels)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--min-seconds", type=float, default=2.0)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's)")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent, help="folder of the plot")
    ap.add_argument("--name", default=None, help="record name (default models_speed_DEVICE)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    torch.manual_seed(0)
    nets = {m: DepthPoseModel(m, 2, args.width_mult, args.levels).to(device).eval() for m in ("cube", "equi")}
    rows = []
    for h in args.heights:
        rgb = torch.rand(1, 3, h, 2 * h, device=device)
        depth_cube = torch.rand(1, 6, 1, h // 2, h // 2, device=device)
        try:
            with torch.inference_mode():
                t_cube = time_call(functools.partial(cube_pipeline, nets["cube"], rgb), device, args.repeats, args.min_seconds)
                t_equi = time_call(functools.partial(equi_pipeline, nets["equi"], rgb), device, args.repeats, args.min_seconds)
                t_conv = time_call(functools.partial(conversions, rgb, depth_cube), device, args.repeats, 0.5)
        except (RuntimeError, MemoryError) as exc:  # out of memory at the largest sizes
            print(f"height {h}: skipped ({str(exc).splitlines()[0]})")
            break
        rows.append((h, 1 / t_cube, 1 / t_equi, t_equi / t_cube, t_conv / t_cube))
        print(f"H={h}: cube {1 / t_cube:.3f} fps (conversions {100 * t_conv / t_cube:.1f}% of it), equi {1 / t_equi:.3f} fps, speed-up {t_equi / t_cube:.2f}x", flush=True)
    label = torch.cuda.get_device_name(device) if device.type == "cuda" else f"CPU, {torch.get_num_threads()} threads"
    print(f"\n{label}; DispNet width_mult={args.width_mult}, levels={args.levels}, batch 1, median of >= {args.repeats} runs\n")
    print("| equirect H x W | cube faces | cubemap fps (incl. Phi, Phi^-1) | EQUI fps | speed-up cube/EQUI | conversions share |")
    print("|---|---|---|---|---|---|")
    for h, fc, fe, sp, conv in rows:
        print(f"| {h} x {2 * h} | 6 x {h // 2}^2 | {fc:.3f} | {fe:.3f} | {sp:.2f}x | {100 * conv:.1f}% |")
    if rows:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
        hs = [r[0] for r in rows]
        a.plot(hs, [r[1] for r in rows], "o-", label="cubemap (ours, incl. conversions)")
        a.plot(hs, [r[2] for r in rows], "s-", label="EQUI")
        a.set(xlabel="equirect height (px)", ylabel="frames per second", xscale="log", yscale="log", title=label)
        a.set_xticks(hs, [str(x) for x in hs], minor=False)
        a.set_xticks([], minor=True)
        a.legend()
        b.plot(hs, [r[3] for r in rows], "o-")
        b.axhline(1, color="grey", lw=0.8)
        b.set(xlabel="equirect height (px)", ylabel="speed-up cube / EQUI", xscale="log", title="speed-up")
        b.set_xticks(hs, [str(x) for x in hs], minor=False)
        b.set_xticks([], minor=True)
        fig.tight_layout()
        path = args.out / f"models_speed_{device.type}.png"
        fig.savefig(path, dpi=120)
        print(f"\nplot: {path}")
    write_record(
        args.name or f"models_speed_{device.type}", path=args.json, parameters=vars(args) | {"device_name": label},
        what=f"Inference frames per second of the cubemap and EQUI DispNet (width_mult {args.width_mult}, "
             f"{args.levels} levels, batch 1, {label}), the cubemap's including its equirect/cube conversions",
        figures={f"cube_over_equi_{h}": (sp, "x") for h, _, _, sp, _ in rows}
        | {f"cube_fps_{h}": (fc, "fps") for h, fc, _, _, _ in rows} | {f"equi_fps_{h}": (fe, "fps") for h, _, fe, _, _ in rows},
        data={"rows": [dict(zip(("height", "cube_fps", "equi_fps", "speedup", "conversion_share"), r, strict=True))
                       for r in rows]})


if __name__ == "__main__":
    main()
