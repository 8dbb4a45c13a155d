"""Time the encoders of one frame's five files (a record in bench/results/).

Renders one frame of a generated scene at the default quality, then writes each file
``--reps`` times, the writers alternating so that this VM's drift hits them alike, and
prints the median milliseconds and the bytes of each. Pillow's PNG encoder and the
numpy sRGB curve are timed beside the ones the pipeline uses, for comparison.

Usage::

    .venv/bin/python bench/bench_write.py --height 512 --reps 20
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="studio")
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--name", default=None, help="record name (default write_HEIGHT)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from PIL import Image

    from panosuncg import fileio, scenes
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(0, scenes.load_preset(args.preset))
    d = scenes.to_mitsuba(scene)
    T = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=4, min_frames=2))[0].T_wc[1]
    r = FrameRenderer(d, scenes.shape_labels(d), RenderSettings(height=args.height, rgb_exr=True))
    r.render(T, 0)
    frame = r.render(T, 1)
    lin = frame["rgb_linear"]
    out = Path(tempfile.mkdtemp(prefix="bench_write_"))

    def pillow_png(path: Path, a: np.ndarray) -> None:
        with fileio.atomic_path(path) as tmp:
            Image.fromarray(a).save(tmp, format="PNG", compress_level=1)

    jobs = {
        "rgb_png": ("rgb.png", lambda p: fileio.write_png(p, frame["rgb"])),
        "rgb_png_pillow": ("rgb_pillow.png", lambda p: pillow_png(p, frame["rgb"])),
        "semantic_png": ("semantic.png", lambda p: fileio.write_png(p, frame["semantic"])),
        "semantic_png_pillow": ("semantic_pillow.png", lambda p: pillow_png(p, frame["semantic"])),
        "normal_exr": ("normal.exr", lambda p: fileio.write_normal_exr(p, frame["normal"])),
        "depth_exr": ("depth.exr", lambda p: fileio.write_depth_exr(p, frame["depth"])),
        "srgb8_drjit": (None, lambda p: r.srgb8(lin)),
        "srgb8_numpy": (None, lambda p: fileio.linear_to_srgb8(lin)),
    }
    times: dict[str, list[float]] = {k: [] for k in jobs}
    for _ in range(args.reps):
        for key, (name, fn) in jobs.items():
            t = time.perf_counter()
            fn(out / name if name else None)
            times[key].append(time.perf_counter() - t)
    res = {key: {"median_ms": 1e3 * float(np.median(v)), "min_ms": 1e3 * float(np.min(v)),
                 "bytes": (out / jobs[key][0]).stat().st_size if jobs[key][0] else None}
           for key, v in times.items()}
    print(json.dumps({"height": args.height, "reps": args.reps, "writers": res}, indent=2))
    write_record(
        args.name or f"write_{args.height}", path=args.json, parameters=vars(args), data={"writers": res},
        what=f"Milliseconds to encode each file of one denoised {args.height}x{2 * args.height} frame (median of "
             f"{args.reps}), against Pillow and numpy",
        figures={f"{k}_ms": (v["median_ms"], "ms") for k, v in res.items()})


if __name__ == "__main__":
    main()
