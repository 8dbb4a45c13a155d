"""Frame time of this tree against another checkout, alternating, on the same machine.

Runs ``bench/bench_render.py`` (a 512x1024 frame at the default quality of each tree, the
default preset's scene 0) from each tree in turn, ``--rounds`` times (old, new, old, new,
...), each in its own process with its own ``PYTHONPATH``, and writes both trees' figures
and the ratios of the medians as a record (``bench/record.py``) in ``bench/results/``.

Usage::

    git worktree add /tmp/base main
    .venv/bin/python bench/ab_frame_time.py /tmp/base --rounds 2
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
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)

KEYS = ("pipelined_frame_s", "pipelined_frame_cpu_s", "frame_total_s", "frame_total_cpu_s", "bare_mi_render_s",
        "bare_mi_render_cpu_s", "bare_frozen_loop_s", "geometry_s", "guides_s", "oidn_s", "scene_load_s")


def run_tree(tree: Path, args) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = Path(f.name)
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, str(tree / "bench" / "bench_render.py"), "--preset", args.preset, "--height",
           str(args.height), "--frames", str(args.frames), "--json", str(out)]
    subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=tree / "bench")
    rec = json.loads(out.read_text())
    res = rec["data"]["frame"] if "data" in rec else rec["frame"]  # a record, or an older tree's plain JSON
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
    ap.add_argument("--name", default=None, help="record name (default frame_time_ab_PRESET)")
    ap.add_argument("--json", type=Path, default=None, help="record path (default bench/results/NAME.MACHINE.json)")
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
    commits = {n: commit(t) for n, t in trees.items()}
    print(json.dumps({"median": med, "ratio_new_over_old": ratio}, indent=1))
    write_record(
        args.name or f"frame_time_ab_{args.preset}", path=args.json, commit=commits["new"], parameters=vars(args),
        what=f"Frame time of bench_render.py ({args.preset}, {args.height}x{2 * args.height}, default quality) for two "
             "checkouts alternating, as new/old ratios of medians",
        figures={f"{k.removesuffix('_s')}_ratio": (ratio[k], "x") for k in ("pipelined_frame_s", "frame_total_s",
                                                                              "bare_frozen_loop_s") if k in ratio},
        data={"loadavg_during": load, "commits": commits, "wall_s": round(time.perf_counter() - t0, 1), "runs": runs,
              "median": med, "ratio_new_over_old": ratio},
        notes=f"A/B of {commits['new'][:7]} (new) against {commits['old'][:7]} (old)")


if __name__ == "__main__":
    main()
