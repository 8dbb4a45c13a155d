"""Frame time of this tree against another checkout, alternating, on the same machine.

Runs ``bench/bench_render.py`` (a 512x1024 frame at the default quality of each tree, the
default preset's scene 0) from each tree in turn, ``--rounds`` times (old, new, old, new,
...), each in its own process with its own ``PYTHONPATH``, and writes both trees' figures
and the ratios of the medians to ``--json``.

Usage::

    git worktree add /tmp/base main
    .venv/bin/python bench/ab_frame_time.py /tmp/base --rounds 2 --json bench/results/frame_time_ab.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import machine_info  # bench/machine.py (scripts run from bench/ on sys.path)

KEYS = ("pipelined_frame_s", "pipelined_frame_cpu_s", "frame_total_s", "frame_total_cpu_s", "bare_mi_render_s",
        "bare_mi_render_cpu_s", "bare_frozen_loop_s", "geometry_s", "guides_s", "oidn_s", "scene_load_s")


def run_tree(tree: Path, args) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = Path(f.name)
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, str(tree / "bench" / "bench_render.py"), "--preset", args.preset, "--height",
           str(args.height), "--frames", str(args.frames), "--json", str(out)]
    subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=tree / "bench")
    res = json.loads(out.read_text())["frame"]
    out.unlink()
    return {k: res[k] for k in KEYS if k in res}


def commit(tree: Path) -> str:
    return subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="the other checkout (the old code)")
    ap.add_argument("--preset", default="apartment")
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    here = Path(__file__).resolve().parents[1]
    trees = {"old": args.other.resolve(), "new": here}
    runs: dict[str, list[dict]] = {"old": [], "new": []}
    t0 = time.perf_counter()
    load = [os.getloadavg()]
    for k in range(args.rounds):
        for name in ("old", "new") if k % 2 == 0 else ("new", "old"):
            runs[name].append(run_tree(trees[name], args))
            print(name, json.dumps(runs[name][-1]), flush=True)
            load.append(os.getloadavg())
    med = {n: {k: float(np.median([r[k] for r in rs])) for k in rs[0]} for n, rs in runs.items()}
    ratio = {k: med["new"][k] / med["old"][k] for k in med["new"] if k in med["old"]}
    rec = {"command": " ".join([Path(sys.executable).name, *sys.argv]), "parameters": vars(args) | {
        "other": str(args.other), "json": str(args.json)}, "machine": machine_info(), "loadavg_during": load,
        "commits": {n: commit(t) for n, t in trees.items()}, "wall_s": round(time.perf_counter() - t0, 1),
        "runs": runs, "median": med, "ratio_new_over_old": ratio}
    print(json.dumps({"median": med, "ratio_new_over_old": ratio}, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rec, indent=1) + "\n")


if __name__ == "__main__":
    main()
