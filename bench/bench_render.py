"""Rendering and build throughput on this machine (a record in bench/results/, see bench/record.py).

Measures, on a generated scene and a planned trajectory:

- a complete frame (RGB path-traced at the given quality + OIDN + geometry passes,
  written to disk) and its parts, median over frames after two warm-up frames, one
  frame at a time; and as ``render_frames`` runs a trajectory (a frame denoised and the
  one before it written on background threads while the next one traces), as seconds
  per frame of the loop after two warm-up frames;
- a bare ``mi.render`` of the same frame (same scene, sensor, path integrator and spp),
  as a user calls it and as the pipeline runs it (both traced every call) and under
  ``dr.freeze`` (kept for comparison: the pipeline no longer freezes, see
  docs/design/rendering.md), each in a loop over the poses alternating with the pipelined loop, and
  the pipeline's overhead over both;
- peak resident memory of the process;
- optionally (``--dask``) a small build with 1 and 2 Dask workers (frames/s);
- the projected core-hours of the ``panosuncg`` preset from the measured frame time;
- with ``--quality``, how close each path-tracer setting gets to a converged render and
  how long its RGB stage takes (the table the default quality was chosen from);
- with ``--guides SEED``, the same for the denoiser's guide-ray patterns (``GUIDE_PATTERNS``).

Usage::

    .venv/bin/python bench/bench_render.py --preset studio --height 512 --frames 8 [--dask]
    .venv/bin/python bench/bench_render.py --preset apartment --height 512 --guides 1000
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)


def median(xs: list[float]) -> float:
    return float(np.median(xs))


def frame_benchmark(preset: str, height: int, spp: int, max_depth: int, rr_depth: int, frames: int, quality: str,
                    denoise: bool = True) -> dict:
    from panosuncg import scenes
    from panosuncg.dataset.build import peak_rss_mib
    from panosuncg.render.renderer import FrameRenderer, RenderSettings, write_frame
    from panosuncg.render.trajectory import render_frames
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(0, scenes.load_preset(preset))
    d = scenes.to_mitsuba(scene)
    poses = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=frames + 2, min_frames=4))[0].T_wc
    poses = np.resize(poses, (frames + 2, 4, 4))  # the planner may return fewer: cycle through them
    settings = RenderSettings(height=height, spp=spp, max_depth=max_depth, rr_depth=rr_depth, denoise=denoise,
                              denoise_quality=quality)
    t0 = time.perf_counter()
    r = FrameRenderer(d, scenes.shape_labels(d), settings)
    load_s = time.perf_counter() - t0
    mi, dr = r.mi, r.dr
    out = Path(tempfile.mkdtemp(prefix="bench_render_"))
    rows = []

    def timed(row: dict, key: str, fn):
        w, c = time.perf_counter(), time.process_time()
        value = fn()
        row[key + "_s"], row[key + "_cpu_s"] = time.perf_counter() - w, time.process_time() - c
        return value

    for i, T in enumerate(poses):
        row: dict = {}
        frame = timed(row, "frame_total", lambda T=T, i=i: (f := r.render(T, i), write_frame(out, i, f))[0])
        timed(row, "write", lambda frame=frame, i=i: write_frame(out, i, frame))
        timed(row, "geometry", lambda T=T: r.geometry(T))
        r.sensor.set_pose(T)
        color = timed(row, "bare_mi_render", lambda i=i: np.asarray(mi.render(r.scene, seed=i, spp=spp), dtype=np.float32))
        if denoise:
            aux = timed(row, "guides", lambda T=T: r.guides(T))
            timed(row, "oidn", lambda color=color, aux=aux: r.denoiser(color, *aux))
        rows.append(row)
    res = {k: median([row[k] for row in rows[2:]]) for k in rows[0]}

    def per_frame(step) -> float:
        """Seconds per frame of a loop over all poses after the first 2 (its throughput)."""
        stamps = [time.perf_counter()]
        for i, T in enumerate(poses):
            step(i, T)
            stamps.append(time.perf_counter())
        return (stamps[-1] - stamps[2]) / (len(stamps) - 3)

    def bare(i, T):
        r.sensor.set_pose(T)
        np.asarray(mi.render(r.scene, seed=i, spp=spp), dtype=np.float32)

    def frozen_kernel(scene, origin, rot, seed):
        r.sensor.origin, r.sensor.rot = origin, rot
        return mi.render(scene, seed=seed, spp=spp)

    frozen = dr.freeze(frozen_kernel)

    def bare_frozen(i, T):
        r.sensor.set_pose(T)
        gc.disable()  # as FrameRenderer does around frozen kernels
        try:
            np.asarray(frozen(r.scene, r.sensor.origin, r.sensor.rot, mi.UInt32(i)), dtype=np.float32)
        finally:
            gc.enable()

    # What a trajectory render or build chunk achieves: render_frames denoises frame i and
    # writes frame i - 1 on background threads while frame i + 1 traces; seconds (and CPU
    # seconds) per frame after the first two. The bare renders run in the same kind of
    # loop, alternating with it (this VM drifts).
    loops: dict[str, list[float]] = {"bare_loop": [], "bare_frozen_loop": [], "pipelined": []}
    for _ in range(2):
        loops["bare_loop"].append(per_frame(bare))
        loops["bare_frozen_loop"].append(per_frame(bare_frozen))
        stamps: list[tuple[float, float]] = []
        render_frames(r, poses, out / "pipelined", range(len(poses)), 0, skip_existing=False,
                      on_frame=lambda _i, stamps=stamps: stamps.append((time.perf_counter(), time.process_time())))
        (w0, c0), (w1, c1) = stamps[1], stamps[-1]
        loops["pipelined"].append((w1 - w0) / (len(stamps) - 2))
        res["pipelined_frame_cpu_s"] = (c1 - c0) / (len(stamps) - 2)
    res.update({f"{k}_runs_s": v for k, v in loops.items()})
    res["pipelined_frame_s"] = median(loops["pipelined"])
    res["bare_loop_s"], res["bare_frozen_loop_s"] = median(loops["bare_loop"]), median(loops["bare_frozen_loop"])
    res["pipelined_overhead_vs_bare"] = res["pipelined_frame_s"] / res["bare_loop_s"] - 1
    res["pipelined_overhead_vs_bare_frozen"] = res["pipelined_frame_s"] / res["bare_frozen_loop_s"] - 1
    res["overhead_vs_bare"] = res["frame_total_s"] / res["bare_mi_render_s"] - 1
    res["overhead_vs_bare_cpu"] = res["frame_total_cpu_s"] / res["bare_mi_render_cpu_s"] - 1
    res.update(scene_load_s=load_s, first_frame_s=rows[0]["frame_total_s"], frozen_recordings=r.recordings,
               faces=int(len(scene.mesh(include_emitters=True).faces)), variant=mi.variant(),
               peak_rss_mib=peak_rss_mib())
    return res


# (spp, max_depth, rr_depth) rows of the quality table; the first is the old default.
QUALITY_CONFIGS = ((4, 4, 5), (1, 8, 1), (2, 6, 1), (2, 8, 1), (4, 8, 1), (8, 8, 1))


def quality_table(preset: str, height: int, ref_spp: int = 512, ref_depth: int = 12) -> list[dict]:
    """Error of the stored 8-bit sRGB against a converged render, and the RGB stage's time.

    For each (spp, max_depth, rr_depth) of ``QUALITY_CONFIGS``, with and without OIDN
    "fast" (guides from ``GUIDE_OFFSETS``): MAE / RMSE of 8-bit sRGB and SSIM of its grey level against a
    ``ref_spp``-spp, ``max_depth`` ``ref_depth`` render (so the bias of a short
    ``max_depth`` counts as error, as it should), averaged over 2 poses x 2 seeds; wall
    seconds of path tracing + guides + OIDN (median).
    """
    from skimage.metrics import structural_similarity

    from panosuncg import scenes
    from panosuncg.fileio import linear_to_srgb8
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(0, scenes.load_preset(preset))
    d = scenes.to_mitsuba(scene)
    poses = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=6, min_frames=4))[0].T_wc[[1, 4]]
    r = FrameRenderer(d, scenes.shape_labels(d), RenderSettings(height=height, modalities=("rgb",)))
    mi = r.mi
    ref_int = mi.load_dict({"type": "path", "max_depth": ref_depth})
    refs = []
    for T in poses:
        r.sensor.set_pose(T)
        chunks = [np.asarray(mi.render(r.scene, integrator=ref_int, seed=1000 + j, spp=64)) for j in range(ref_spp // 64)]
        refs.append(linear_to_srgb8(np.mean(chunks, axis=0)).astype(float))
    rows = []
    for spp, depth, rr in QUALITY_CONFIGS:
        integrator = mi.load_dict({"type": "path", "max_depth": depth, "rr_depth": rr})
        for oidn in (False, True):
            errs, secs = [], []
            for k, T in enumerate(poses):
                for seed in (7, 8):
                    r.sensor.set_pose(T)
                    t = time.perf_counter()
                    c = np.asarray(mi.render(r.scene, integrator=integrator, seed=seed + 10 * k, spp=spp), dtype=np.float32)
                    if oidn:
                        c = r.denoiser(c, *r.guides(T))
                    secs.append(time.perf_counter() - t)
                    img = linear_to_srgb8(np.maximum(c, 0)).astype(float)
                    e = img - refs[k]
                    errs.append((np.abs(e).mean(), np.sqrt((e**2).mean()),
                                 structural_similarity(img.mean(-1), refs[k].mean(-1), data_range=255)))
            mae, rmse, ssim = np.mean(errs, axis=0)
            rows.append({"spp": spp, "max_depth": depth, "rr_depth": rr, "oidn": "fast" if oidn else "-",
                         "rgb_stage_s": median(secs), "mae": float(mae), "rmse": float(rmse), "ssim": float(ssim)})
            print(json.dumps(rows[-1]), flush=True)
    return rows


# Candidate guide-ray patterns ((x, y) in a pixel); "jittered4" is the 4 random rays per
# pixel of Mitsuba's aov integrator that the guides used until 2026-12-18.
GUIDE_PATTERNS = {
    "centre1": ((0.5, 0.5),),
    "rooks2": ((0.25, 0.25), (0.75, 0.75)),
    "rooks3": ((1 / 6, 1 / 2), (1 / 2, 5 / 6), (5 / 6, 1 / 6)),
    "grid4": ((0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)),
    "rooks4": ((0.375, 0.125), (0.875, 0.375), (0.625, 0.875), (0.125, 0.625)),
    # Patterns whose first ray is the pixel centre, the ray the geometry passes need.
    "centre_anti3": ((0.5, 0.5), (1 / 6, 5 / 6), (5 / 6, 1 / 6)),
    "centre_diag3": ((0.5, 0.5), (1 / 6, 1 / 6), (5 / 6, 5 / 6)),
    "centre_rooks4": ((0.5, 0.5), (1 / 6, 1 / 2), (1 / 2, 5 / 6), (5 / 6, 1 / 6)),
}


def guide_table(preset: str, seed: int, height: int, spp: int = 1, ref_spp: int = 256) -> list[dict]:
    """Error of the denoised frame for each guide pattern, and the guides' time.

    The same ``spp``-spp colour images (2 poses x 2 seeds) are denoised with guides from each of
    ``GUIDE_PATTERNS`` and from 4 jittered rays; MAE / RMSE of 8-bit sRGB against a
    ``ref_spp``-spp render with the same integrator (so only the denoising counts as error),
    and the median seconds of the guides pass.
    """
    from panosuncg import scenes
    from panosuncg.fileio import linear_to_srgb8
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(seed, scenes.load_preset(preset))
    d = scenes.to_mitsuba(scene)
    labels = scenes.shape_labels(d)
    poses = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=6, min_frames=4))[0].T_wc[[1, 4]]
    settings = RenderSettings(height=height, modalities=("rgb",))
    r = FrameRenderer(d, labels, settings)
    mi = r.mi
    refs, colours = [], []
    for k, T in enumerate(poses):
        r.sensor.set_pose(T)
        chunks = [np.asarray(mi.render(r.scene, seed=1000 + j, spp=64)) for j in range(ref_spp // 64)]
        refs.append(linear_to_srgb8(np.maximum(np.mean(chunks, axis=0), 0)).astype(float))
        colours += [(k, np.asarray(mi.render(r.scene, seed=s + 10 * k, spp=spp), dtype=np.float32)) for s in (7, 8)]
    aov = mi.load_dict({"type": "aov", "aovs": "albedo:albedo,nn:sh_normal"})

    def jittered(T, i):
        r.sensor.set_pose(T)
        a = np.asarray(mi.render(r.scene, integrator=aov, seed=3 + i, spp=4), dtype=np.float32)
        return np.clip(a[..., :3], 0, 1), a[..., 3:6]

    rows = []
    for name in ("jittered4", *GUIDE_PATTERNS):
        if name == "jittered4":
            guides, rays = jittered, 4
        else:
            rg = FrameRenderer(d, labels, settings, guide_offsets=GUIDE_PATTERNS[name])
            guides, rays = (lambda T, i, rg=rg: rg.guides(T)), len(GUIDE_PATTERNS[name])
        errs = []
        for i, (k, colour) in enumerate(colours):
            img = linear_to_srgb8(np.maximum(r.denoiser(colour, *guides(poses[k], i)), 0)).astype(float)
            e = img - refs[k]
            errs.append((np.abs(e).mean(), np.sqrt((e**2).mean())))
        secs = []
        for i in range(8):
            t = time.perf_counter()
            guides(poses[i % 2], i)
            secs.append(time.perf_counter() - t)
        mae, rmse = np.mean(errs, axis=0)
        rows.append({"guides": name, "rays": rays, "mae": float(mae), "rmse": float(rmse), "guides_s": median(secs[2:])})
        print(json.dumps(rows[-1]), flush=True)
    return rows


def dask_scaling(tmp: Path) -> dict:
    """Frames/s of the same small build with 1 worker x 2 threads and 2 workers x 1 thread."""
    from panosuncg.dataset.build import build
    from panosuncg.dataset.config import config_from_dict

    cfg = config_from_dict({
        "name": "bench", "scenes": {"preset": "tiny", "count": 2, "seed": 0},
        "splits": {"train": 2}, "trajectories": {"count": 1, "params": {"frames": 16, "min_frames": 4, "clearance": 0.3}},
        "render": {"height": 128, "spp": 16}, "compute": {"chunk_frames": 8},
    })
    out = {}
    for workers in (1, 2):
        t = time.perf_counter()
        rep = build(cfg, tmp / f"w{workers}", workers=workers)
        dt = time.perf_counter() - t
        out[f"workers_{workers}"] = {"seconds": dt, "frames": rep.frames, "frames_per_s": rep.frames / dt,
                                     "peak_worker_rss_mib": max(rep.peak_rss_mib.values())}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="studio")
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--spp", type=int, default=None, help="default: RenderSettings().spp")
    ap.add_argument("--max-depth", type=int, default=None)
    ap.add_argument("--rr-depth", type=int, default=None)
    ap.add_argument("--no-denoise", action="store_true", help="RGB without OIDN (and without its guides)")
    ap.add_argument("--oidn", default=None, help="OIDN quality (default: RenderSettings)")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--dask", action="store_true", help="also measure Dask scaling 1 -> 2 workers")
    ap.add_argument("--quality", action="store_true",
                    help="only the quality table: error vs a converged render at --height for QUALITY_CONFIGS")
    ap.add_argument("--guides", type=int, default=None, metavar="SEED",
                    help="only the guide-ray table: scene SEED of --preset at --height and --spp, each GUIDE_PATTERNS entry")
    ap.add_argument("--name", default=None, help="record name (default render_PRESET_HEIGHT)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from panosuncg.dataset.config import load_build_config
    from panosuncg.render.renderer import RenderSettings

    settings = {"preset": args.preset, "height": args.height}
    if args.quality or args.guides is not None:
        rows = (quality_table(args.preset, args.height) if args.quality
                else guide_table(args.preset, args.guides, args.height, args.spp or RenderSettings().spp))
        kind = "quality" if args.quality else "guides"
        key = (lambda r: f"spp{r['spp']}_depth{r['max_depth']}_rr{r['rr_depth']}_{r['oidn'].replace('-', 'raw')}"
               ) if args.quality else (lambda r: r["guides"].replace(" ", "_").replace("-", "_"))
        write_record(
            args.name or f"render_{kind}_{args.preset}_{args.height}", path=args.json, parameters=vars(args),
            what=("Error (MAE of 8-bit sRGB) of each path-tracer setting against a converged render, and its RGB stage time"
                  if args.quality else "Error (MAE of 8-bit sRGB) of the denoised frame for each guide-ray pattern"),
            figures={f"{key(r)}_mae": (r["mae"], "") for r in rows}, data={"rows": rows})
        return
    dflt = RenderSettings()
    spp, depth, quality = args.spp or dflt.spp, args.max_depth or dflt.max_depth, args.oidn or dflt.denoise_quality
    rr = args.rr_depth or dflt.rr_depth
    res = {"settings": {**settings, "spp": spp, "max_depth": depth, "rr_depth": rr,
                        "oidn": "off" if args.no_denoise else quality}}
    load_before = os.getloadavg()
    res["frame"] = frame = frame_benchmark(args.preset, args.height, spp, depth, rr, args.frames, quality,
                                           not args.no_denoise)
    paper = load_build_config("panosuncg")
    n = paper.scenes.count * paper.trajectories.count * paper.trajectory_config().frames
    scale = (paper.render.height / args.height) ** 2
    res["projection_panosuncg"] = {
        "frames": n, "assumes": "measured frame time scaled by pixel count to the preset's height",
        "core_hours_from_cpu_time": n * frame["frame_total_cpu_s"] * scale / 3600,
    }
    if args.dask:
        with tempfile.TemporaryDirectory() as tmp:
            res["dask"] = dask_scaling(Path(tmp))
    res["loadavg_before"] = load_before
    print(json.dumps(res, indent=2, default=float))
    figures = {"pipelined_frame_s": (frame["pipelined_frame_s"], "s"),
               "pipelined_frame_cpu_s": (frame["pipelined_frame_cpu_s"], "s"),
               "frame_one_at_a_time_s": (frame["frame_total_s"], "s"),
               "bare_mi_render_s": (frame["bare_loop_s"], "s"), "bare_frozen_mi_render_s": (frame["bare_frozen_loop_s"], "s"),
               "peak_rss_mib": (frame["peak_rss_mib"], "MiB"),
               "core_hours_panosuncg": (res["projection_panosuncg"]["core_hours_from_cpu_time"], "core-hours")}
    figures |= {f"{k}_s": (frame[f"{k}_s"], "s") for k in ("oidn", "guides", "geometry") if f"{k}_s" in frame}
    if args.dask:
        figures |= {f"dask_{w}_frames_per_s": (v["frames_per_s"], "frames/s") for w, v in res["dask"].items()}
    oidn = "no OIDN" if args.no_denoise else f"OIDN {quality}"
    write_record(
        args.name or f"render_{args.preset}_{args.height}" + ("_raw" if args.no_denoise else ""), path=args.json,
        parameters=vars(args), data=res,
        what=f"A complete {args.height}x{2 * args.height} frame of a `{args.preset}` scene ({spp} spp, {depth} segments, "
             f"roulette from {rr}, {oidn}, geometry passes, 5 files) as `render`/`build` run it, and its parts",
        figures=figures)

if __name__ == "__main__":
    main()
