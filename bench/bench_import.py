"""Import of a big scan-like mesh: wall time and peak memory of ``panosuncg scene import``.

    .venv/bin/python bench/bench_import.py [--triangles 1000000] [--seed 3] [--mesh FILE] [--plan]
                                          [--name NAME] [--json PATH]

Without ``--mesh``, a "typical apartment scan" is made from a procedural apartment (seed
``--seed``): all geometry as one mesh, its largest triangles split until there are at least
``--triangles``,
vertices jittered by 3 mm (sensor noise), per-vertex colours, binary PLY, z up, no part
names: what a phone or Matterport scan export looks like. The import runs in a fresh
process (``scene import`` CLI), so its peak resident memory (``ru_maxrss`` of the child),
wall and CPU time (user + system) include loading Python, trimesh and the file. On a
shared machine compare CPU time: the wall time there includes waiting for a core. With ``--plan`` a trajectory
is planned on the imported folder too (``trajectory plan --count 1``), also in a fresh process.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import write_record  # noqa: E402


def make_scan(path: Path, triangles: int, seed: int) -> int:
    """Write the scan-like PLY; returns its triangle count."""
    import trimesh

    from panosuncg.scenes import generate_scene, load_preset

    scene = generate_scene(seed, load_preset("apartment"))
    mesh = scene.mesh(include_emitters=False)
    mesh.merge_vertices()
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    while len(f) < triangles:  # split the largest triangles (one into four) until there are enough
        area = trimesh.triangles.area(v[f])
        k = min(len(f), (triangles - len(f)) // 3 + 1)
        v, f = trimesh.remesh.subdivide(v, f, face_index=np.argsort(-area, kind="stable")[:k])
    rng = np.random.default_rng(seed)
    v = v + rng.normal(0.0, 0.003, v.shape)
    colours = rng.integers(60, 230, (len(v), 4), dtype=np.uint8)
    colours[:, 3] = 255
    out = trimesh.Trimesh(v, f, vertex_colors=colours, process=False)
    path.write_bytes(out.export(file_type="ply", encoding="binary"))
    return len(f)


def run_child(cmd: list[str]) -> dict:
    """Wall time, peak RSS (MiB) and output of one fresh process."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    before, peak = r0.ru_maxrss, r1.ru_maxrss
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{res.stderr}")
    # ru_maxrss of children is the largest of all children so far: run the biggest last or alone
    return {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "loadavg_after": os.getloadavg(), "peak_rss_mib": round(max(peak, before) / 1024, 1),
            "stderr": res.stderr.strip().splitlines(), "stdout": res.stdout.strip().splitlines()}


ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--mesh", type=Path, default=None, help="import this file instead of the made scan")
    ap.add_argument("--plan", action="store_true", help="also plan one trajectory on the imported scene")
    ap.add_argument("--keep", type=Path, default=None, help="also copy the made scan here")
    ap.add_argument("--name", default=None, help="record name (default import_1m for the made scan, else import_FILE)")
    ap.add_argument("--json", type=Path, default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    exe = str(Path(sys.executable).with_name("panosuncg"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.mesh is None:
            t0 = time.perf_counter()
            mesh = tmp / "scan.ply"
            n = make_scan(mesh, args.triangles, args.seed)
            if args.keep:
                args.keep.write_bytes(mesh.read_bytes())
            print(f"made {mesh.name}: {n:,} triangles, {mesh.stat().st_size / 2**20:.0f} MiB in "
                  f"{time.perf_counter() - t0:.1f} s")
        else:
            mesh, n = args.mesh, None
        imp = run_child([exe, "scene", "import", str(mesh), "--out", str(tmp / "scene")])
        print(f"import: {imp['wall_s']} s wall, {imp['cpu_s']} s CPU, peak {imp['peak_rss_mib']} MiB")
        print("\n".join("  " + line for line in imp["stderr"]))
        parameters = {"triangles": n, "seed": args.seed, "mesh": str(args.mesh) if args.mesh else "made scan",
                      "file_mib": round(mesh.stat().st_size / 2**20, 1), "plan": args.plan}
        data = {"import": imp, "limits": {"wall_s": 10.0, "peak_rss_mib": 2048.0},
                # on a shared machine the wall time includes waiting for a core; CPU time does not
                "within_limits": {"wall": imp["wall_s"] < 10.0, "cpu": imp["cpu_s"] < 10.0,
                                  "memory": imp["peak_rss_mib"] < 2048.0}}
        if args.plan:
            plan = run_child([exe, "trajectory", "plan", str(tmp / "scene"), "--count", "1", "--no-plot",
                              "--out", str(tmp / "trajs")])
            print(f"plan: {plan['wall_s']} s, peak (of all children so far) {plan['peak_rss_mib']} MiB")
            data["plan"] = plan
    name = args.name or ("import_1m" if args.mesh is None and n == 1_000_002 else
                         f"import_{args.mesh.stem if args.mesh else n}")
    write_record(name, path=args.json, parameters=parameters, data=data,
                 what=f"`panosuncg scene import` of {'a made scan' if args.mesh is None else args.mesh.name} "
                      f"({parameters['file_mib']} MiB): wall time, CPU time and peak memory",
                 figures={"wall_s": (imp["wall_s"], "s"), "cpu_s": (imp["cpu_s"], "s"),
                          "peak_rss_mib": (imp["peak_rss_mib"], "MiB")})

if __name__ == "__main__":
    main()
