"""Peer comparison: the same scene and pose in Mitsuba 3 (ours) and Blender Cycles.

Blender (``bpy`` 5.0.1 from PyPI) lives in its own virtual environment, so this script
has three steps run by two interpreters::

    .venv/bin/python bench/bench_blender.py prepare --dir /tmp/bb --height 512 --spp 16
    /work/bpyenv/bin/python bench/bench_blender.py cycles --dir /tmp/bb
    .venv/bin/python bench/bench_blender.py compare --dir /tmp/bb [--retime]

``prepare`` generates the scene (``scene.glb``: glTF y-up, which Blender's importer
converts back to our z-up world) and a pose, renders it with our pipeline's path tracer
(same resolution, samples and bounce limit; no denoising on either side) and times it,
plus Mitsuba renders at other sample counts for the equal-time noise comparison.
``cycles`` imports the glTF, gives emitters their radiance (``emission`` in the mesh
extras), puts an equirectangular panoramic camera at the pose and times Cycles on the
CPU with the same thread count. ``compare`` prints the throughput ratio (with ``--retime``
against the median of Mitsuba timed both before and after Cycles), the noise (RMSE in
8-bit sRGB against each renderer's own high-sample reference) at each sample count, and
the ratio at equal noise (Mitsuba's noise scaled as 1/sqrt(spp) to Cycles' at its highest
sample count) and writes them as a record (``bench/record.py``) in ``bench/results/``.
Bounces: Mitsuba ``max_depth = d`` (d path segments) corresponds to Cycles
``max_bounces = d - 1``. Russian roulette: Mitsuba's ``rr_depth = r`` (roulette on the rays
leaving the r-th surface hit and later) is Cycles ``min_light_bounces = r - 1`` (its
default 0 = our ``rr_depth = 1``); ``rr_depth >= d`` turns it off on both sides, so that
both trace exactly the same path lengths (the two roulettes differ: Cycles continues with
probability sqrt(throughput), Mitsuba with throughput, so with roulette on Cycles traces
longer paths per sample). Never a test: a peer comparison only.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from machine import machine_info  # bench/machine.py (scripts run from bench/ on sys.path)


def srgb8(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0, 1)
    return np.round(np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055) * 255)


def time_mitsuba(scene_dict: dict, T: np.ndarray, height: int, spp: int, max_depth: int, rr_depth: int,
                 light_sampling: str, runs: int = 3) -> tuple[list[float], list[float], np.ndarray]:
    """Wall and CPU seconds of ``runs`` RGB renders once the frozen kernel replays, and the last image."""
    from panosuncg import scenes
    from panosuncg.render.renderer import FrameRenderer, RenderSettings

    r = FrameRenderer(scene_dict, scenes.shape_labels(scene_dict), RenderSettings(
        height=height, spp=spp, max_depth=max_depth, rr_depth=rr_depth, light_sampling=light_sampling, denoise=False,
        modalities=("rgb",)))
    r.rgb(T, 0)  # warm-up: trace and compile
    for k in range(4):  # dr.freeze records again on the next calls with new seeds (inputs become opaque)
        n = r.recordings["rgb"]
        r.rgb(T, 1000 + k)
        if r.recordings["rgb"] == n:
            break
    times, cpu = [], []
    for i in range(runs):
        t, c = time.perf_counter(), time.process_time()
        img = r.rgb(T, i + 1)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return times, cpu, img


def prepare(args) -> None:
    import drjit as dr

    from panosuncg import scenes
    from panosuncg._mitsuba import mitsuba
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    dflt = RenderSettings()  # imported here: the `cycles` step runs in Blender's environment
    args.max_depth = dflt.max_depth if args.max_depth is None else args.max_depth
    args.rr_depth = dflt.rr_depth if args.rr_depth is None else args.rr_depth
    args.light_sampling = args.light_sampling or dflt.light_sampling
    out = Path(args.dir)
    out.mkdir(parents=True, exist_ok=True)
    dr.set_thread_count(args.threads)
    scene = scenes.generate_scene(args.seed, scenes.load_preset(args.preset))
    scenes.save_scene(scene, out / "scene")
    T = plan_trajectories(scene, 1, args.seed, TrajectoryConfig(frames=4, min_frames=2))[0].T_wc[0]
    d = scenes.to_mitsuba(scene)
    times, cpu, img = time_mitsuba(d, T, args.height, args.spp, args.max_depth, args.rr_depth, args.light_sampling)
    np.save(out / "mitsuba.npy", img)
    noise = {}
    for spp in args.noise_spp:
        t_spp, _, img_spp = time_mitsuba(d, T, args.height, spp, args.max_depth, args.rr_depth, args.light_sampling, runs=1)
        np.save(out / f"mitsuba_spp{spp}.npy", img_spp)
        noise[spp] = t_spp[0]
    meta = {"T_wc": T.tolist(), "height": args.height, "spp": args.spp, "max_depth": args.max_depth, "rr_depth": args.rr_depth,
            "light_sampling": args.light_sampling, "threads": args.threads, "mitsuba_s": float(np.median(times)), "mitsuba_s_runs": times,
            "mitsuba_cpu_s": float(np.median(cpu)), "mitsuba_cpu_s_runs": cpu, "mitsuba_noise_s": noise,
            "ref_spp": args.ref_spp, "noise_spp": args.noise_spp, "variant": mitsuba().variant(), "machine": machine_info(),
            "preset": args.preset, "seed": args.seed}
    ref = FrameRenderer(d, scenes.shape_labels(d), RenderSettings(height=args.height, spp=args.ref_spp,
                                                                 max_depth=args.max_depth, rr_depth=args.rr_depth,
                                                                 light_sampling=args.light_sampling, denoise=False, modalities=("rgb",)))
    np.save(out / "mitsuba_ref.npy", ref.rgb(T, 99))
    (out / "meta.json").write_text(json.dumps(meta, indent=2))
    print(json.dumps(meta, indent=2))


def _area_emitter(obj, e: np.ndarray) -> None:
    """Give ``obj`` materials that emit as Mitsuba's ``area`` emitter in ``scenes.to_mitsuba``:
    radiance ``e`` (a texture times mean(e) where the glTF links an emissive texture), from
    the front side only (Mitsuba's area lights are one-sided; Cycles' mesh lights emit from
    both sides unless told), reflecting nothing (Mitsuba gives emitters a black BSDF).
    Each object gets its own copy: the glTF shares one material between lights of different
    radiance (their emissive factors clip to 1 and compare equal)."""
    for slot in obj.material_slots:
        if slot.material is None:
            continue
        mat = slot.material.copy()
        slot.link = "OBJECT"
        slot.material = mat
        nt = mat.node_tree
        bsdf = nt.nodes.get("Principled BSDF")
        tex = next((lk.from_socket for lk in nt.links if lk.to_node == bsdf and lk.to_socket.name == "Emission Color"), None)
        emit = nt.nodes.new("ShaderNodeEmission")
        if tex is not None:
            nt.links.new(tex, emit.inputs["Color"])
            emit.inputs["Strength"].default_value = float(e.mean())
        else:
            emit.inputs["Color"].default_value = (*(e / max(e.max(), 1e-9)), 1.0)
            emit.inputs["Strength"].default_value = float(e.max())
        black = nt.nodes.new("ShaderNodeBsdfDiffuse")
        black.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(nt.nodes.new("ShaderNodeNewGeometry").outputs["Backfacing"], mix.inputs["Fac"])
        nt.links.new(emit.outputs["Emission"], mix.inputs[1])
        nt.links.new(black.outputs["BSDF"], mix.inputs[2])
        out = next(n for n in nt.nodes if n.type == "OUTPUT_MATERIAL")
        nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])
        mat.cycles.emission_sampling = "FRONT"


def cycles(args) -> None:
    import bpy

    out = Path(args.dir)
    meta = json.loads((out / "meta.json").read_text())
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(out / "scene" / "scene.glb"))
    for obj in bpy.context.scene.objects:
        emission = (obj.data.get("emission") or obj.get("emission")) if obj.type == "MESH" else None
        if emission is not None:
            _area_emitter(obj, np.asarray(list(emission), float))
    cam_data = bpy.data.cameras.new("pano")
    cam_data.type = "PANO"
    cam_data.panorama_type = "EQUIRECTANGULAR"
    cam = bpy.data.objects.new("pano", cam_data)
    bpy.context.scene.collection.objects.link(cam)
    T = np.asarray(meta["T_wc"])
    # OpenCV camera (x right, y down, z forward) -> Blender camera (x right, y up, looks along -z).
    M = T.copy()
    M[:3, :3] = T[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    import mathutils

    cam.matrix_world = mathutils.Matrix(M.tolist())
    sc = bpy.context.scene
    sc.camera = cam
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.render.resolution_x, sc.render.resolution_y = 2 * meta["height"], meta["height"]
    sc.render.resolution_percentage = 100
    sc.render.threads_mode = "FIXED"
    sc.render.threads = meta["threads"]
    sc.render.use_persistent_data = True
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    bounces = meta["max_depth"] - 1
    sc.cycles.max_bounces = bounces
    sc.cycles.diffuse_bounces = sc.cycles.glossy_bounces = sc.cycles.transmission_bounces = bounces
    sc.cycles.transparent_max_bounces = bounces
    sc.cycles.min_light_bounces = min(max(meta["rr_depth"] - 1, 0), bounces)  # see the module docstring
    sc.cycles.caustics_reflective = sc.cycles.caustics_refractive = True
    sc.cycles.sample_clamp_indirect = 0.0
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.view_settings.view_transform = "Standard"

    cpu: list[float] = []

    def render(spp: int, name: str) -> float:
        sc.cycles.samples = spp
        sc.render.filepath = str(out / f"{name}.exr")
        t, c = time.perf_counter(), time.process_time()
        bpy.ops.render.render(write_still=True)
        cpu.append(time.process_time() - c)
        return time.perf_counter() - t

    render(1, "cycles_warmup")  # BVH build, kernel load (kept by persistent data)
    if args.orientation_only:
        return
    res = {"cycles_s": [render(meta["spp"], "cycles") for _ in range(2)], "blender": bpy.app.version_string}
    res["cycles_cpu_s"] = cpu[1:3]
    res["cycles_noise_s"] = {spp: render(spp, f"cycles_spp{spp}") for spp in meta["noise_spp"]}
    res["cycles_ref_s"] = render(meta["ref_spp"], "cycles_ref")
    (out / "cycles.json").write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))


def _read_exr(path: Path) -> np.ndarray:
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        ch = f.channels()
        return np.stack([np.asarray(ch[c].pixels, np.float32) for c in ("R", "G", "B")], -1)


def compare(args) -> None:
    from PIL import Image

    out = Path(args.dir)
    meta = json.loads((out / "meta.json").read_text())
    cyc = json.loads((out / "cycles.json").read_text())
    t_c = float(np.median(cyc["cycles_s"]))
    timed = {"before_cycles": meta.get("mitsuba_s_runs", [meta["mitsuba_s"]])}
    timed_cpu = {"before_cycles": meta.get("mitsuba_cpu_s_runs", [meta["mitsuba_cpu_s"]])}
    if args.retime:  # this VM's speed drifts over the minutes Cycles takes: time ours again
        import drjit as dr

        from panosuncg.render.trajectory import scene_for_render

        dr.set_thread_count(meta["threads"])
        timed["after_cycles"], timed_cpu["after_cycles"], _ = time_mitsuba(
            scene_for_render(out / "scene")[0], np.asarray(meta["T_wc"]), meta["height"], meta["spp"],
            meta["max_depth"], meta["rr_depth"], meta.get("light_sampling", "uniform"))
    t_m = float(np.median(sum(timed.values(), [])))
    c_m, c_c = float(np.median(sum(timed_cpu.values(), []))), float(np.median(cyc["cycles_cpu_s"]))
    rm, rc = np.load(out / "mitsuba_ref.npy"), _read_exr(out / "cycles_ref.exr")

    def rmse(a, ref):
        return float(np.sqrt(np.mean((srgb8(a) - srgb8(ref)) ** 2)))

    noise = {"mitsuba": {spp: {"s": s, "rmse_srgb8": rmse(np.load(out / f"mitsuba_spp{spp}.npy"), rm)}
                         for spp, s in meta["mitsuba_noise_s"].items()},
             "cycles": {spp: {"s": s, "rmse_srgb8": rmse(_read_exr(out / f"cycles_spp{spp}.exr"), rc)}
                        for spp, s in cyc["cycles_noise_s"].items()}}
    # Equal noise: Mitsuba's sample count for Cycles' noise at its highest count, scaling
    # Mitsuba's RMSE at its highest count as 1/sqrt(spp), and the time that would take.
    (s_m, n_m), (s_c, n_c) = (max(noise[k].items(), key=lambda kv: int(kv[0])) for k in ("mitsuba", "cycles"))
    spp_eq = int(s_m) * (n_m["rmse_srgb8"] / n_c["rmse_srgb8"]) ** 2
    t_eq = n_m["s"] * spp_eq / int(s_m)
    equal_noise = {"cycles_spp": int(s_c), "cycles_s": n_c["s"], "mitsuba_spp": spp_eq, "mitsuba_s": t_eq,
                   "speedup": n_c["s"] / t_eq}
    # Same scene on both sides? Mean radiance of the references, emitters (> 5) and the rest.
    lit = rm.max(-1) > 5.0
    same_scene = {part: float(rc[m].mean() / max(rm[m].mean(), 1e-12)) for part, m in (("emitters", lit), ("rest", ~lit))}
    side = np.concatenate([srgb8(np.load(out / "mitsuba.npy")), srgb8(_read_exr(out / "cycles.exr"))], 0)
    Image.fromarray(side.astype(np.uint8)).save(out / "side_by_side.png")
    res = {"resolution": f"{2 * meta['height']}x{meta['height']}", "spp": meta["spp"], "max_depth": meta["max_depth"],
           "rr_depth": meta.get("rr_depth"),
           "light_sampling": meta.get("light_sampling", "uniform"), "threads": meta["threads"], "mitsuba_s": t_m, "mitsuba_s_runs": timed,
           "cycles_s": t_c, "cycles_s_runs": cyc["cycles_s"], "speedup": t_c / t_m,
           "mitsuba_cpu_s": c_m, "cycles_cpu_s": c_c, "speedup_cpu": c_c / c_m,
           "blender": cyc["blender"], "variant": meta["variant"], "machine": meta.get("machine"), "noise_equal_time": noise,
           "equal_noise": equal_noise, "cycles_over_mitsuba_mean": same_scene}
    print(json.dumps(res, indent=2))
    (out / "compare.json").write_text(json.dumps(res, indent=2))
    from record import (
        write_record,  # here, not at the top: the ``cycles`` step runs in Blender's Python
    )

    scene = f"{meta.get('preset', 'scene')}_{meta.get('seed', 0)}"
    write_record(
        args.name or f"blender_{scene}_rr{meta.get('rr_depth')}", path=args.json, machine=meta.get("machine"),
        parameters={**{k: meta.get(k) for k in ("preset", "seed", "height", "spp", "max_depth", "rr_depth",
                                                 "light_sampling", "threads", "ref_spp", "noise_spp")},
                    "dir": str(out), "retime": args.retime},
        what=f"Mitsuba (ours) against Blender Cycles {cyc['blender']} on the same scene, pose and lights at "
             f"{res['resolution']}, {meta['spp']} spp, {meta['max_depth']} segments: wall-time ratio at equal samples "
             "and at equal noise",
        figures={"mitsuba_s": (t_m, "s"), "cycles_s": (t_c, "s"), "speedup": (t_c / t_m, "x"),
                 "speedup_cpu": (c_c / c_m, "x"), "speedup_equal_noise": (equal_noise["speedup"], "x")},
        data=res)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="step", required=True)
    p = sub.add_parser("prepare")
    p.add_argument("--preset", default="studio")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--height", type=int, default=512)
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--max-depth", type=int, help="path segments (default: the renderer's)")
    p.add_argument("--rr-depth", type=int,
                   help="Mitsuba rr_depth (default: the renderer's, 1 = Russian roulette like Cycles' default)")
    p.add_argument("--light-sampling", choices=["grid", "uniform"],
                   help="Mitsuba's light choice for next-event estimation (default: the renderer's)")
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--ref-spp", type=int, default=256)
    p.add_argument("--noise-spp", type=int, nargs="+", default=[4, 16, 64])
    for name in ("prepare", "cycles", "compare"):
        q = p if name == "prepare" else sub.add_parser(name)
        q.add_argument("--dir", required=True)
        if name == "cycles":
            q.add_argument("--orientation-only", action="store_true", help="only the 1-spp warm-up render")
        if name == "compare":
            q.add_argument("--retime", action="store_true",
                           help="time Mitsuba again after Cycles; the ratio uses the median of all its runs")
            q.add_argument("--name", default=None, help="record name (default blender_PRESET_SEED_rrR)")
            q.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    {"prepare": prepare, "cycles": cycles, "compare": compare}[args.step](args)


if __name__ == "__main__":
    main()
