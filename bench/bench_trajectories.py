"""Time trajectory planning: 5 trajectories per scene, free space + planning + exact checks.

Scenes: the 4-room box fixture (``box_rooms(2, 2)``, independent of the generator) and
procedural ``apartment`` / ``large`` scenes. Reports wall time per scene (median and
max over seeds), the free-space share, how many trajectories came out shorter than
asked, how many cross a door, the smallest clearance measured on the mesh, and the
largest yaw rate and bend.

    .venv/bin/python bench/bench_trajectories.py --seeds 5
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)

from panosuncg.testing import box_rooms
from panosuncg.trajectories import Planner, TrajectoryConfig
from panosuncg.trajectories.planner import turn_angles


def scenes(seeds: int):
    yield "box_rooms(2, 2) (4 rooms)", [box_rooms(2, 2)] * seeds
    from panosuncg.scenes import generate_scene, load_preset

    for preset in ("apartment", "large"):
        meshes = []
        for s in range(seeds):
            scene = generate_scene(s, load_preset(preset))
            meshes.append((scene.mesh(), len(scene.rooms)))
        rooms = sorted({r for _, r in meshes})
        yield f"{preset} ({'/'.join(map(str, rooms))} rooms)", [m for m, _ in meshes]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--count", type=int, default=5)
    ap.add_argument("--name", default=None, help="record name (default trajectories)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    cfg, rows = TrajectoryConfig(), []
    print(f"| scene | seeds | tris | plan {args.count}: wall median / max | CPU median | short | door | "
          "min clearance | max yaw rate | max bend |")
    print("|:--|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    for name, meshes in scenes(args.seeds):
        times, cpu, short, door, clr, yaw, bend = [], [], 0, 0, np.inf, 0.0, 0.0
        for seed, mesh in enumerate(meshes):
            t0, c0 = time.perf_counter(), time.process_time()
            trajs = Planner(mesh, cfg).plan(args.count, seed)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            for tr in trajs:
                short += len(tr) < cfg.frames
                door += tr.meta["planner"]["crosses_door"]
                clr = min(clr, tr.meta["planner"]["min_clearance_m"])
                fwd = tr.T_wc[:, :3, 2]
                yaw = max(yaw, float(np.abs(np.diff(np.unwrap(np.arctan2(fwd[:, 1], fwd[:, 0])))).max() * cfg.fps))
                bend = max(bend, float(turn_angles(tr.positions).max()))
        n = len(meshes) * args.count
        rows.append({"scene": name, "seeds": len(meshes), "triangles": len(meshes[0].faces),
                     "wall_median_s": float(np.median(times)), "wall_max_s": max(times), "cpu_median_s": float(np.median(cpu)),
                     "short": short, "door": door, "trajectories": n, "min_clearance_m": clr,
                     "max_yaw_rate_deg_s": math.degrees(yaw), "max_bend_deg": math.degrees(bend)})
        print(f"| {name} | {len(meshes)} | {len(meshes[0].faces)} | {np.median(times):.2f} s / {max(times):.2f} s "
              f"| {np.median(cpu):.2f} s | {short}/{n} | {door}/{n} | {clr:.3f} m | {math.degrees(yaw):.1f} deg/s | {math.degrees(bend):.1f} deg |")


    slug = {r["scene"]: r["scene"].split(" ")[0].split("(")[0] for r in rows}
    write_record(
        args.name or "trajectories", path=args.json, parameters=vars(args),
        what=f"Planning {args.count} trajectories per scene with the default TrajectoryConfig, exact mesh checks "
             "included: wall and CPU time, clearance, yaw rate, bends",
        figures={f"{slug[r['scene']]}_plan_wall_median_s": (r["wall_median_s"], "s") for r in rows}
        | {f"{slug[r['scene']]}_plan_cpu_median_s": (r["cpu_median_s"], "s") for r in rows}
        | {f"{slug[r['scene']]}_min_clearance_m": (r["min_clearance_m"], "m") for r in rows},
        data={"rows": rows})


if __name__ == "__main__":
    main()
