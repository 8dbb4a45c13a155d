"""Sampling the chosen light: ``panosuncg_path``'s triangle table against Mitsuba's emitter calls.

Renders the same poses of a generated scene with the integrator's light-triangle table
(``emitter_triangles``, the default) and with the same light grid but Mitsuba's
``emitter.sample_direction`` (``triangles=None``), alternating the two ``--rounds`` times,
and reports seconds per frame (median of the frames after the first of each round, which
traces and compiles) and the image mean (the two must agree: same samples). Writes a record
(bench/record.py) in bench/results/. Never a test: it times things.

Usage::

    .venv/bin/python bench/bench_emitter_table.py --preset apartment --seed 1000 --height 256 --spp 16 --max-depth 4 --rr-depth 5
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="apartment")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--height", type=int, default=256)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--rr-depth", type=int, default=9, help="9 with max-depth 8: no roulette")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--name", default=None, help="record name (default emitter_table_PRESET_HEIGHT)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from panosuncg import scenes
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(args.seed, scenes.load_preset(args.preset))
    d = scenes.to_mitsuba(scene)
    poses = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=8, min_frames=4))[0].T_wc
    settings = RenderSettings(height=args.height, spp=args.spp, max_depth=args.max_depth, rr_depth=args.rr_depth,
                              denoise=False, modalities=("rgb",))
    rows = []
    for rnd in range(args.rounds):
        for variant in ("mitsuba emitter calls", "triangle table"):
            r = FrameRenderer(d, scenes.shape_labels(d), settings)
            grid = r.scene.integrator().grid
            if variant != "triangle table":
                r.scene.integrator().set_light_grid(dict(grid, triangles=None))
            times, means = [], []
            for i in range(args.frames):
                r.sensor.set_pose(poses[i % len(poses)])
                t = time.perf_counter()
                img = np.asarray(r.mi.render(r.scene, seed=i, spp=args.spp))
                times.append(time.perf_counter() - t)
                means.append(float(img.mean()))
            rows.append({"round": rnd, "variant": variant, "frame_s": float(np.median(times[1:])),
                         "frames_s": times, "image_mean": float(np.mean(means))})
            print(f"round {rnd} {variant:22s} {rows[-1]['frame_s']:.2f} s/frame  mean {rows[-1]['image_mean']:.5f}",
                  flush=True)
            del r
    med = {v: float(np.median([r["frame_s"] for r in rows if r["variant"] == v])) for v in ("mitsuba emitter calls",
                                                                                         "triangle table")}
    write_record(
        args.name or f"emitter_table_{args.preset}_{args.height}", path=args.json, parameters=vars(args),
        what=f"Seconds per {args.height}x{2 * args.height} {args.spp}-spp frame ({args.max_depth} segments, roulette from "
             f"{args.rr_depth}) with Mitsuba's emitter calls and with the light-triangle table, alternating",
        figures={"emitter_calls_frame_s": (med["mitsuba emitter calls"], "s"),
                 "triangle_table_frame_s": (med["triangle table"], "s"),
                 "table_over_calls": (med["triangle table"] / med["mitsuba emitter calls"], "x")},
        data={"rows": rows})


if __name__ == "__main__":
    main()
