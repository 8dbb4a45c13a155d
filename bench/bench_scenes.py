"""Scene generator benchmark: variety over many seeds, generation speed, geometric checks.

    .venv/bin/python bench/bench_scenes.py --seeds 50 [--preset apartment] [--check] [--exposure K] [--json out.json]

Prints a Markdown report (distributions of room counts, floor areas, objects per
category, triangles; generation time per scene, wall clock and CPU; with ``--check``
the free-space reachability and manifold intersection results per scene; with
``--exposure K`` the 8-bit histograms of equirect renders (H = 64, 32 spp, Mitsuba
``path`` integrator with default settings) from every room centre of the first K scenes).
"""

from __future__ import annotations

import argparse
import collections
import json
import platform
import time

import numpy as np


def _stats(x) -> str:
    x = np.asarray(x, dtype=np.float64)
    return (f"mean {x.mean():.2f}, min {x.min():.2f}, p50 {np.median(x):.2f}, p90 {np.percentile(x, 90):.2f}, "
            f"max {x.max():.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--preset", default="apartment")
    ap.add_argument("--check", action="store_true", help="also run reachability and intersection checks")
    ap.add_argument("--exposure", type=int, default=0, metavar="K", help="render rooms of the first K scenes")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    t_import = time.perf_counter()
    from panosuncg.scenes import generate_scene, load_preset
    from panosuncg.scenes.validate import free_space_map, intersections, unreachable_rooms

    cfg = load_preset(args.preset)
    generate_scene(10**6, cfg)  # warm-up: imports, lazy modules, FFT plans
    t_import = time.perf_counter() - t_import

    rows = []
    for seed in range(args.first, args.first + args.seeds):
        t0, c0 = time.perf_counter(), time.process_time()
        scene = generate_scene(seed, cfg)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        s = scene.summary()
        row = {"seed": seed, "wall_s": wall, "cpu_s": cpu, **s,
               "l_shaped": sum(len(r.polygon) == 6 for r in scene.rooms), "windows": len(scene.windows),
               "doors": len(scene.doors), "materials": len(scene.materials),
               "ceiling_height": scene.rooms[0].ceiling_height}
        if args.check:
            row["unreachable"] = unreachable_rooms(scene, free_space_map(scene))
            row["intersections"] = len(intersections(scene))
        rows.append(row)

    n = len(rows)
    print(f"## Scenes: preset `{args.preset}`, seeds {args.first}..{args.first + n - 1}\n")
    print(f"Machine: 2-core CPU, 24 GiB, no GPU ({platform.processor() or platform.machine()}), "
          f"Python {platform.python_version()}; warm-up incl. imports {t_import:.2f} s\n")
    print("| quantity | distribution |\n|---|---|")
    rc = collections.Counter(r["rooms"] for r in rows)
    print(f"| rooms per scene | {', '.join(f'{k}: {rc[k]}' for k in sorted(rc))} |")
    types = collections.Counter(t for r in rows for t in r["room_types"])
    print(f"| room types (total) | {', '.join(f'{k}: {v}' for k, v in sorted(types.items()))} |")
    print(f"| L-shaped rooms | {sum(r['l_shaped'] for r in rows)} in {sum(r['rooms'] for r in rows)} rooms |")
    print(f"| floor area m² | {_stats([r['floor_area_m2'] for r in rows])} |")
    print(f"| ceiling height m | {_stats([r['ceiling_height'] for r in rows])} |")
    print(f"| doors / windows per scene | {_stats([r['doors'] for r in rows])} / {_stats([r['windows'] for r in rows])} |")
    print(f"| object instances per scene | {_stats([sum(r['objects_per_class'].values()) for r in rows])} |")
    print(f"| triangles per scene | {_stats([r['triangles'] for r in rows])} |")
    print(f"| materials (textures) per scene | {_stats([r['materials'] for r in rows])} |")
    print(f"| generation wall time s | {_stats([r['wall_s'] for r in rows])} |")
    print(f"| generation CPU time s | {_stats([r['cpu_s'] for r in rows])} |")
    four = [r for r in rows if r["rooms"] == 4]
    if four:
        print(f"| 4-room scenes: wall s / CPU s | {_stats([r['wall_s'] for r in four])} / "
              f"{_stats([r['cpu_s'] for r in four])} (n = {len(four)}) |")
    if args.check:
        bad_r = [r["seed"] for r in rows if r["unreachable"]]
        bad_i = [r["seed"] for r in rows if r["intersections"]]
        print(f"| scenes with an unreachable room (free-space map, 0.35 m clearance) | {len(bad_r)} {bad_r} |")
        print(f"| scenes with interpenetrating solids (manifold3d) | {len(bad_i)} {bad_i} |")
    classes = sorted({k for r in rows for k in r["objects_per_class"]})
    print("\nObject instances per category (per scene):\n")
    print("| class | mean | min | max | scenes with it |\n|---|---|---|---|---|")
    for c in classes:
        v = np.array([r["objects_per_class"].get(c, 0) for r in rows])
        print(f"| {c} | {v.mean():.2f} | {v.min()} | {v.max()} | {(v > 0).sum()}/{n} |")
    if args.exposure:
        _exposure(cfg, range(args.first, args.first + args.exposure))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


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
