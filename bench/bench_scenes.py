"""Scene generator benchmark: variety over many seeds, generation speed, geometric checks.

    .venv/bin/python bench/bench_scenes.py --seeds 50 [--preset apartment] [--check] [--json out.json]

Prints a Markdown report (distributions of room counts, floor areas, objects per
category, triangles; generation time per scene, wall clock and CPU; with ``--check``
the free-space reachability and manifold intersection results per scene).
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
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
