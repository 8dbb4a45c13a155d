"""Scene generator benchmark: variety over many seeds, generation speed, depth, geometric checks.

    .venv/bin/python bench/bench_scenes.py --seeds 100 [--preset apartment] [--depth K] [--check]
        [--exposure K] [--baseline old.json] [--name NAME] [--json PATH]
    .venv/bin/python bench/bench_scenes.py --build panosuncg --depth 103

Prints a Markdown report (distributions of room counts, floor areas and areas per room
type, furnishing objects per scene and per room, objects per category, triangles;
generation time per scene, wall clock and CPU; with ``--depth K`` the range depth seen
along 5 planned trajectories (the paper build's count) in each of the first K scenes;
with ``--build NAME`` the scenes, trajectory count and planner settings of that build
config (``panosuncg/presets/build_NAME.toml``) instead, so every trajectory is planned
as the build plans it;
with ``--check`` the free-space reachability and manifold intersection results per scene;
with ``--exposure K`` the 8-bit histograms of equirect renders (H = 64, 32 spp, Mitsuba
``path`` integrator with default settings) from every room centre of the first K scenes).

Depth is a cheap ray cast (trimesh + Embree, emitters included as Mitsuba sees them) of
an equirect grid of ``2 D x D`` directions from every ``--frame-step``-th frame; the
statistics are over those rays, unweighted like the pixels of a frame. Writes a record
(``bench/record.py``, in ``bench/results/``): command, parameters, machine, commit, summary figures and the per-scene rows;
``--baseline`` embeds the summary of an earlier record (e.g. the previous generator's).
"""

from __future__ import annotations

import argparse
import collections
import json
import platform
import subprocess
import time
from pathlib import Path

import numpy as np
from machine import machine_info  # bench/machine.py (scripts run from bench/ on sys.path)
from record import write_record

DEPTH_CAP = 10.0  # the benchmark's max_depth (SPEC 6), metres


def _stats(x) -> str:
    x = np.asarray(x, dtype=np.float64)
    return (f"mean {x.mean():.2f}, min {x.min():.2f}, p50 {np.median(x):.2f}, p90 {np.percentile(x, 90):.2f}, "
            f"max {x.max():.2f}")


def _summary(x) -> dict:
    x = np.asarray(x, dtype=np.float64)
    return {"mean": float(x.mean()), "min": float(x.min()), "p50": float(np.median(x)),
            "p90": float(np.percentile(x, 90)), "max": float(x.max())}


def _commit() -> str:
    """The commit of the checkout whose ``panosuncg`` is imported (``+dirty`` with local changes)."""
    import panosuncg

    root = Path(panosuncg.__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True).stdout
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head.strip() + ("+dirty" if dirty.strip() else "")


def trajectory_depths(scene, seed: int, count: int = 5, frame_step: int = 4, res: int = 32,
                      config=None) -> tuple[np.ndarray, list[int]]:
    """Range depth (m; inf where a ray escapes) of ``2 res x res`` equirect directions from every
    ``frame_step``-th frame of ``count`` trajectories planned in ``scene`` (planner ``config``):
    float64 [frames, rays], and the trajectories' frame counts."""
    import trimesh

    from panosuncg.trajectories.planner import plan_trajectories

    trajs = plan_trajectories(scene, count, seed, config)
    mesh = scene.mesh(include_emitters=True)
    caster = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    lat = (np.arange(res) + 0.5) / res * np.pi - np.pi / 2
    lon = (np.arange(2 * res) + 0.5) / (2 * res) * 2 * np.pi
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    dirs = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], -1).reshape(-1, 3)
    centres = np.concatenate([t.positions[::frame_step] for t in trajs])
    origins = np.repeat(centres, len(dirs), axis=0)
    loc, ray, _ = caster.intersects_location(origins, np.tile(dirs, (len(centres), 1)), multiple_hits=False)
    r = np.full(len(origins), np.inf)
    r[ray] = np.linalg.norm(loc - origins[ray], axis=1)
    return r.reshape(len(centres), len(dirs)), [len(t) for t in trajs]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--preset", default="apartment")
    ap.add_argument("--build", default=None, help="use the scenes and trajectories of this build config")
    ap.add_argument("--depth", type=int, default=0, metavar="K", help="depth along trajectories in the first K scenes")
    ap.add_argument("--frame-step", type=int, default=4)
    ap.add_argument("--check", action="store_true", help="also run reachability and intersection checks")
    ap.add_argument("--exposure", type=int, default=0, metavar="K", help="render rooms of the first K scenes")
    ap.add_argument("--baseline", default=None, help="a record of this benchmark to quote beside this one")
    ap.add_argument("--name", default=None, help="record name (default scenes_PRESET or scenes_BUILD_build)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    t_import = time.perf_counter()
    from panosuncg.scenes import generate_scene, load_preset
    from panosuncg.scenes.classes import STRUCTURE
    from panosuncg.scenes.validate import free_space_map, intersections, unreachable_rooms

    cfg, seeds, n_traj, traj_cfg = load_preset(args.preset), range(args.first, args.first + args.seeds), 5, None
    if args.build:
        from panosuncg.dataset.config import load_build_config

        bc = load_build_config(args.build)
        cfg, seeds, n_traj, traj_cfg = (bc.scene_config(), [s for _, s in bc.scene_ids()], bc.trajectories.count,
                                        bc.trajectory_config())
        args.preset, args.first, args.seeds = f"{bc.scenes.preset} (build {args.build})", seeds[0], len(seeds)
    generate_scene(10**6, cfg)  # warm-up: imports, lazy modules, FFT plans
    t_import = time.perf_counter() - t_import
    load_before, commit = machine_info()["loadavg"], _commit()  # the code that ran, even if HEAD moves

    rows = []
    for k, seed in enumerate(seeds):
        t0, c0 = time.perf_counter(), time.process_time()
        scene = generate_scene(seed, cfg)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        s = scene.summary()
        furniture = {o.instance for o in scene.objects if o.semantic not in STRUCTURE}
        row = {"seed": seed, "wall_s": wall, "cpu_s": cpu, **s, "objects": len(furniture),
               "room_areas": [[r.type, round(r.area, 3)] for r in scene.rooms],
               "l_shaped": sum(len(r.polygon) == 6 for r in scene.rooms), "windows": len(scene.windows),
               "doors": len(scene.doors), "open_plan": sum(d.width > 1.6 for d in scene.doors),
               "materials": len(scene.materials), "ceiling_height": scene.rooms[0].ceiling_height}
        if args.check:
            row["unreachable"] = unreachable_rooms(scene, free_space_map(scene))
            row["intersections"] = len(intersections(scene))
        if k < args.depth:
            t1 = time.perf_counter()
            d, lengths = trajectory_depths(scene, seed, n_traj, args.frame_step, config=traj_cfg)
            fin = d[np.isfinite(d)]
            row["depth"] = {"trajectory_frames": lengths,
                            "frames": int(d.shape[0]), "rays": int(d.size), "escaped": int((~np.isfinite(d)).sum()),
                            "median": float(np.median(fin)), "p95": float(np.percentile(fin, 95)),
                            "max": float(fin.max()), "frac_at_cap": float((fin >= DEPTH_CAP).mean()),
                            "frames_reaching_cap": int(np.any(d >= DEPTH_CAP, axis=1).sum()),
                            "seconds": time.perf_counter() - t1}
            row["_depth_rays"] = fin
        rows.append(row)

    n = len(rows)
    summary = _report(args, rows, n, t_import)
    if args.exposure:
        _exposure(cfg, range(args.first, args.first + args.exposure))
    baseline = None
    if args.baseline:
        base = json.loads(Path(args.baseline).read_text())
        baseline = base["data"]["summary"] if "data" in base else base["summary"]
    name = args.name or (f"scenes_{args.build}_build" if args.build else f"scenes_{args.preset}")
    machine = machine_info()
    machine["loadavg_before"] = load_before
    write_record(
        name, path=args.json, commit=commit, machine=machine,
        parameters={k: v for k, v in vars(args).items() if k not in ("json", "baseline", "name")},
        what=f"Procedural homes of {args.preset}, seeds {args.first}-{args.first + n - 1}: rooms, floor area, objects, "
             "triangles, generation time" + (", range depth along planned trajectories" if args.depth else ""),
        figures=_figures(summary), data={"summary": summary, "baseline": baseline,
                                         "scenes": [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]})


def _figures(s: dict) -> dict:
    """The record's headline figures from the summary."""
    out = {"rooms_mean": (s["rooms"]["mean"], "rooms"), "floor_area_mean_m2": (s["floor_area_m2"]["mean"], "m²"),
           "objects_per_room": (s["objects_per_room_pooled"], "objects"),
           "triangles_mean": (s["triangles"]["mean"], "triangles"),
           "generation_cpu_mean_s": (s["generation_cpu_s"]["mean"], "s"),
           "generation_cpu_max_s": (s["generation_cpu_s"]["max"], "s"),
           "generation_wall_mean_s": (s["generation_wall_s"]["mean"], "s")}
    if s.get("depth"):
        out |= {"depth_median_m": (s["depth"]["pooled_median_m"], "m"), "depth_p95_m": (s["depth"]["pooled_p95_m"], "m"),
                "depth_max_m": (s["depth"]["pooled_max_m"], "m")}
    return out

def _report(args, rows: list[dict], n: int, t_import: float) -> dict:
    """Print the Markdown tables; return the summary figures for the JSON record."""
    print(f"## Scenes: preset `{args.preset}`, seeds {args.first}..{args.first + n - 1}\n")
    print(f"Machine: {machine_info()['cpu']}, {machine_info()['cores']} cores (shared; load average "
          f"{', '.join(f'{x:.1f}' for x in machine_info()['loadavg'])}), Python {platform.python_version()}; "
          f"warm-up incl. imports {t_import:.2f} s\n")
    per_type: dict[str, list[float]] = collections.defaultdict(list)
    for r in rows:
        for ty, a in r["room_areas"]:
            per_type[ty].append(a)
    furnished = [r["objects"] / r["rooms"] for r in rows]
    summary = {
        "scenes": n, "rooms": _summary([r["rooms"] for r in rows]),
        "rooms_histogram": dict(sorted(collections.Counter(r["rooms"] for r in rows).items())),
        "floor_area_m2": _summary([r["floor_area_m2"] for r in rows]),
        "area_per_room_type_m2": {k: {**_summary(v), "count": len(v)} for k, v in sorted(per_type.items())},
        "ceiling_height_m": _summary([r["ceiling_height"] for r in rows]),
        "objects": _summary([r["objects"] for r in rows]),
        "objects_per_room": _summary(furnished),
        "objects_per_room_pooled": sum(r["objects"] for r in rows) / sum(r["rooms"] for r in rows),
        "triangles": _summary([r["triangles"] for r in rows]),
        "open_plan_scenes": sum(r["open_plan"] > 0 for r in rows),
        "generation_wall_s": _summary([r["wall_s"] for r in rows]),
        "generation_cpu_s": _summary([r["cpu_s"] for r in rows]),
    }
    print("| quantity | distribution |\n|---|---|")
    rc = summary["rooms_histogram"]
    print(f"| rooms per scene | {', '.join(f'{k}: {v}' for k, v in rc.items())} |")
    types = collections.Counter(t for r in rows for t in r["room_types"])
    print(f"| room types (total) | {', '.join(f'{k}: {v}' for k, v in sorted(types.items()))} |")
    print(f"| L-shaped rooms | {sum(r['l_shaped'] for r in rows)} in {sum(r['rooms'] for r in rows)} rooms |")
    print(f"| scenes with an open-plan kitchen | {summary['open_plan_scenes']}/{n} |")
    print(f"| floor area m² | {_stats([r['floor_area_m2'] for r in rows])} |")
    for ty, v in sorted(per_type.items()):
        print(f"| {ty} m² (n = {len(v)}) | {_stats(v)} |")
    print(f"| ceiling height m | {_stats([r['ceiling_height'] for r in rows])} |")
    print(f"| doors / windows per scene | {_stats([r['doors'] for r in rows])} / {_stats([r['windows'] for r in rows])} |")
    print(f"| furnishing objects per scene | {_stats([r['objects'] for r in rows])} |")
    print(f"| furnishing objects per room (scene means) | {_stats(furnished)}; pooled "
          f"{summary['objects_per_room_pooled']:.2f} |")
    print(f"| object instances per scene (with structure) | {_stats([sum(r['objects_per_class'].values()) for r in rows])} |")
    print(f"| triangles per scene | {_stats([r['triangles'] for r in rows])} |")
    print(f"| materials (textures) per scene | {_stats([r['materials'] for r in rows])} |")
    print(f"| generation wall time s | {_stats([r['wall_s'] for r in rows])} |")
    print(f"| generation CPU time s | {_stats([r['cpu_s'] for r in rows])} |")
    print(f"| scenes over 2 s wall / CPU | {sum(r['wall_s'] > 2 for r in rows)} / {sum(r['cpu_s'] > 2 for r in rows)} |")
    deep = [r for r in rows if "depth" in r]
    if deep:
        rays = np.concatenate([r["_depth_rays"] for r in deep])
        summary["depth"] = {
            "scenes": len(deep), "frame_step": args.frame_step, "rays": int(rays.size),
            "pooled_median_m": float(np.median(rays)), "pooled_p95_m": float(np.percentile(rays, 95)),
            "pooled_max_m": float(rays.max()), "pooled_frac_at_cap": float((rays >= DEPTH_CAP).mean()),
            "scene_median_m": _summary([r["depth"]["median"] for r in deep]),
            "scene_p95_m": _summary([r["depth"]["p95"] for r in deep]),
            "scene_max_m": _summary([r["depth"]["max"] for r in deep]),
            "scenes_reaching_cap": sum(r["depth"]["max"] >= DEPTH_CAP for r in deep),
            "frames_reaching_cap": sum(r["depth"]["frames_reaching_cap"] for r in deep),
            "frames": sum(r["depth"]["frames"] for r in deep),
            "escaped_rays": sum(r["depth"]["escaped"] for r in deep),
            "seconds_per_scene": _summary([r["depth"]["seconds"] for r in deep]),
        }
        dd = summary["depth"]
        lengths = [x for r in deep for x in r["depth"]["trajectory_frames"]]
        summary["depth"]["trajectories"] = len(lengths)
        summary["depth"]["trajectory_frames"] = _summary(lengths)
        print(f"| trajectories planned | {len(lengths)} in {len(deep)} scenes; frames {_stats(lengths)} |")
        print(f"| range depth along the trajectories, pooled ({len(deep)} scenes, {dd['rays']} rays) | median "
              f"{dd['pooled_median_m']:.2f}, p95 {dd['pooled_p95_m']:.2f}, max {dd['pooled_max_m']:.2f} m; "
              f"{100 * dd['pooled_frac_at_cap']:.3f} % of rays >= {DEPTH_CAP:g} m |")
        print(f"| per-scene depth median / p95 / max m | {_stats([r['depth']['median'] for r in deep])} / "
              f"{_stats([r['depth']['p95'] for r in deep])} / {_stats([r['depth']['max'] for r in deep])} |")
        print(f"| scenes / sampled frames with a ray reaching {DEPTH_CAP:g} m | {dd['scenes_reaching_cap']}/{len(deep)} / "
              f"{dd['frames_reaching_cap']}/{dd['frames']} |")
    if args.check:
        bad_r = [r["seed"] for r in rows if r["unreachable"]]
        bad_i = [r["seed"] for r in rows if r["intersections"]]
        print(f"| scenes with an unreachable room (free-space map, 0.35 m clearance) | {len(bad_r)} {bad_r} |")
        print(f"| scenes with interpenetrating solids (manifold3d) | {len(bad_i)} {bad_i} |")
        summary["unreachable_scenes"], summary["intersecting_scenes"] = bad_r, bad_i
    classes = sorted({k for r in rows for k in r["objects_per_class"]})
    print("\nObject instances per category (per scene):\n")
    print("| class | mean | min | max | scenes with it |\n|---|---|---|---|---|")
    for c in classes:
        v = np.array([r["objects_per_class"].get(c, 0) for r in rows])
        print(f"| {c} | {v.mean():.2f} | {v.min()} | {v.max()} | {(v > 0).sum()}/{n} |")
    summary["objects_per_class_mean"] = {c: float(np.mean([r["objects_per_class"].get(c, 0) for r in rows]))
                                         for c in classes}
    return summary


def _exposure(cfg, seeds, height: int = 64, spp: int = 32) -> None:
    from panosuncg._mitsuba import mitsuba
    from panosuncg.fileio import linear_to_srgb8
    from panosuncg.render.sensors import sensor_dict
    from panosuncg.scenes import generate_scene, to_mitsuba

    mi = mitsuba()
    means, clipped, dark, hist = [], [], [], np.zeros(8)
    t0 = time.perf_counter()
    for seed in seeds:
        scene = generate_scene(seed, cfg)
        d = to_mitsuba(scene)
        for room in scene.rooms:
            T = np.eye(4)
            T[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # level camera looking along +x (SPEC 1)
            T[:3, 3] = [*room.centre, 1.5]
            sensor = sensor_dict(mi, "equirect", height, spp)
            sensor["to_world"] = mi.ScalarTransform4f(T)
            img = linear_to_srgb8(np.asarray(mi.render(mi.load_dict({**d, "sensor": sensor, "integrator": {"type": "path"}})))[..., :3])
            means.append(img.mean())
            clipped.append((img.max(-1) >= 255).mean())
            dark.append((img.max(-1) <= 5).mean())
            hist += np.histogram(img.mean(-1), bins=8, range=(0, 256))[0]
    n = len(means)
    print(f"\nExposure: {n} equirect renders ({2 * height}x{height}, {spp} spp, `path` defaults) from room centres "
          f"at 1.5 m, {time.perf_counter() - t0:.0f} s:\n")
    print("| quantity | distribution |\n|---|---|")
    print(f"| mean 8-bit sRGB value | {_stats(means)} |")
    print(f"| clipped pixels (max channel = 255) | {_stats(np.array(clipped) * 100)} % |")
    print(f"| black pixels (max channel <= 5) | {_stats(np.array(dark) * 100)} % |")
    print(f"| renders with mean in [80, 160] | {sum(80 <= m <= 160 for m in means)}/{n} |")
    print(f"| renders with < 2 % clipped | {sum(c < 0.02 for c in clipped)}/{n} |")
    print(f"| luminance histogram, 8 bins of 32 | {' / '.join(f'{100 * h / hist.sum():.1f}' for h in hist)} % |")


if __name__ == "__main__":
    main()
