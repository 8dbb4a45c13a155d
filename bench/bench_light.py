"""Light choice for next-event estimation: Mitsuba's uniform choice against the voxel grid.

For a generated scene and a few poses of a planned trajectory, renders each pose with
``light_sampling = "uniform"`` (Mitsuba's ``path``) and ``"grid"`` (``panosuncg_path``) at
several sample counts, with and without OIDN, and reports the error against a
high-sample reference (mean absolute error and RMSE of 8-bit sRGB), the image mean
(the grid must not change it) and the RGB seconds per frame. Writes a record
(bench/record.py) in bench/results/. Never a test: it times things.

Usage::

    .venv/bin/python bench/bench_light.py --preset apartment --seed 1000 --height 256 --poses 3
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
    ap.add_argument("--poses", type=int, default=3)
    ap.add_argument("--ref-spp", type=int, default=512)
    ap.add_argument("--name", default=None, help="record name (default light_PRESET_SEED_HEIGHT)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from panosuncg import scenes
    from panosuncg.fileio import linear_to_srgb8
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(args.seed, scenes.load_preset(args.preset))
    poses = plan_trajectories(scene, 1, args.seed, TrajectoryConfig(frames=12, min_frames=4))[0].T_wc[: args.poses]
    d = scenes.to_mitsuba(scene)
    labels = scenes.shape_labels(d)

    def renderer(**kw) -> FrameRenderer:
        return FrameRenderer(d, labels, RenderSettings(height=args.height, modalities=("rgb",), **kw))

    # Reference: both estimators are unbiased; average the two at ref_spp / 2 each.
    refs = []
    for ls in ("uniform", "grid"):
        r = renderer(spp=args.ref_spp // 2, light_sampling=ls, denoise=False)
        refs.append([r.rgb(T, 10_000 + i) for i, T in enumerate(poses)])
    ref = [(a + b) / 2 for a, b in zip(*refs, strict=True)]
    ref8 = [linear_to_srgb8(x).astype(np.float64) for x in ref]

    rows = []
    for spp, denoise in ((1, True), (4, True), (1, False), (4, False), (16, False)):
        for ls in ("uniform", "grid"):
            t0 = time.perf_counter()
            r = renderer(spp=spp, light_sampling=ls, denoise=denoise)
            load_s = time.perf_counter() - t0
            r.rgb(poses[0], 1)  # trace and compile
            err, sq, mean, secs = [], [], [], []
            for i, T in enumerate(poses):
                t = time.perf_counter()
                img = r.rgb(T, 7 + i)
                secs.append(time.perf_counter() - t)
                e = linear_to_srgb8(img).astype(np.float64) - ref8[i]
                err.append(np.abs(e).mean())
                sq.append(np.sqrt((e ** 2).mean()))
                mean.append(img.mean() / ref[i].mean())
            rows.append({"spp": spp, "denoise": denoise, "light_sampling": ls, "mae_srgb8": float(np.mean(err)),
                         "rmse_srgb8": float(np.mean(sq)), "mean_over_ref": float(np.mean(mean)),
                         "rgb_s": float(np.median(secs)), "load_s": load_s})
            print(f"{spp:>3} spp  denoise={denoise!s:<5} {ls:<8} MAE {np.mean(err):6.2f}  RMSE {np.mean(sq):6.2f}  "
                  f"mean/ref {np.mean(mean):.4f}  RGB {np.median(secs):.3f} s  load {load_s:.2f} s", flush=True)
    write_record(
        args.name or f"light_{args.preset}_{args.seed}_{args.height}", path=args.json, parameters=vars(args),
        what=f"Error (MAE of 8-bit sRGB against a {args.ref_spp}-spp reference) and RGB time of the light choices "
             "(uniform, grid) at each sample count, raw and denoised",
        figures={f"{r['light_sampling']}_spp{r['spp']}_{'oidn' if r['denoise'] else 'raw'}_mae": (r["mae_srgb8"], "")
                 for r in rows},
        data={"rows": rows})


if __name__ == "__main__":
    main()
