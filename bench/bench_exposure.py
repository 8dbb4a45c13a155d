"""Exposure of rendered frames: how bright, how much clipped, over many scenes.

For ``--scenes`` generated scenes (seeds ``--seed`` ...) of a preset, renders ``--frames``
frames of a planned trajectory per scene at the default quality (denoised, 8-bit sRGB as
written to disk) and records per frame: the mean sRGB value (0-255, all channels), the
fraction of pixels with a channel at 255 (clipped), the same without the pixels that see
a light or a window panel (emitters may clip; surfaces should not), the fraction of dark
pixels (all channels < 16), and the scene's daylight (sun elevation, cloudiness,
sun irradiance). Writes a record (``bench/record.py``: command, parameters, machine, commit, per-frame
rows, summary percentiles) in ``bench/results/``.

Usage::

    .venv/bin/python bench/bench_exposure.py --scenes 20 --frames 3 --height 128
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)


def frame_stats(rgb: np.ndarray, semantic: np.ndarray, emitters: tuple[int, ...]) -> dict:
    """Brightness figures of one uint8 sRGB frame [H, W, 3] with its semantic labels [H, W]."""
    clipped = rgb.max(-1) >= 255
    surface = ~np.isin(semantic, emitters)
    return {"mean": float(rgb.mean()), "clipped": float(clipped.mean()),
            "clipped_surfaces": float(clipped[surface].mean()) if surface.any() else 0.0,
            "dark": float((rgb.max(-1) < 16).mean())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="apartment")
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--height", type=int, default=128)
    ap.add_argument("--name", default=None, help="record name (default exposure_PRESET)")
    ap.add_argument("--json", type=Path, default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from panosuncg import scenes
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.scenes.classes import CLASS_ID
    from panosuncg.scenes.daylight import scene_daylight
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    emitters = (CLASS_ID["light"], CLASS_ID["outside"])
    cfg = scenes.load_preset(args.preset)
    settings = RenderSettings(height=args.height, modalities=("rgb", "semantic"))
    rows, t0 = [], time.perf_counter()
    for seed in range(args.seed, args.seed + args.scenes):
        scene = scenes.generate_scene(seed, cfg)
        dl = scene_daylight(scene)
        traj = plan_trajectories(scene, 1, seed, TrajectoryConfig(frames=max(args.frames, 2), min_frames=2))[0]
        d = scenes.to_mitsuba(scene)
        r = FrameRenderer(d, scenes.shape_labels(d), settings)
        picks = np.linspace(0, len(traj.T_wc) - 1, args.frames).round().astype(int)
        for i in picks:
            f = r.render(traj.T_wc[i], int(i))
            row = {"seed": seed, "frame": int(i), **frame_stats(f["rgb"], f["semantic"], emitters),
                   "windows": len(scene.windows),
                   "sun_elevation": None if dl is None else round(dl.sun_elevation, 2),
                   "cloudiness": None if dl is None else round(dl.cloudiness, 3),
                   "sun_irradiance": None if dl is None else round(float(np.mean(dl.sun_irradiance)), 3)}
            rows.append(row)
            print(json.dumps(row), flush=True)
        del r
    pct = (5, 25, 50, 75, 95)
    summary = {k: dict(zip([f"p{p}" for p in pct], np.percentile([r[k] for r in rows], pct).round(4).tolist(),
                           strict=True)) | {"mean": round(float(np.mean([r[k] for r in rows])), 4)}
               for k in ("mean", "clipped", "clipped_surfaces", "dark")}
    summary["frames"] = len(rows)
    summary["frames_mean_below_60"] = int(sum(r["mean"] < 60 for r in rows))
    summary["frames_mean_above_190"] = int(sum(r["mean"] > 190 for r in rows))
    print(json.dumps(summary, indent=1))
    write_record(
        args.name or f"exposure_{args.preset}", path=args.json, parameters=vars(args),
        what=f"Exposure of {args.preset} frames at {args.height}x{2 * args.height} ({args.scenes} scenes x {args.frames} "
             "frames): mean 8-bit sRGB level and the share of clipped and dark pixels",
        figures={"mean_level_p50": (summary["mean"]["p50"], ""), "clipped_share_mean": (summary["clipped"]["mean"], ""),
                 "clipped_surfaces_share_mean": (summary["clipped_surfaces"]["mean"], ""),
                 "dark_share_mean": (summary["dark"]["mean"], ""),
                 "frames_mean_outside_60_190": (summary["frames_mean_below_60"] + summary["frames_mean_above_190"],
                                                "frames")},
        data={"wall_s": round(time.perf_counter() - t0, 1), "summary": summary, "rows": rows})

if __name__ == "__main__":
    main()
