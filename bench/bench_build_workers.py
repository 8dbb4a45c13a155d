"""Build time against the number of local Dask workers, alternating, in one run.

Runs ``panosuncg build CONFIG --out TMP --workers N`` for each ``--workers`` value, ``--rounds``
times in turn (so drift on a shared VM hits every setting alike), each from an empty folder,
and reports the median wall time, frames per second and the ratio to the first setting.
Checks that every setting wrote the same files (the manifest's file hashes), so the worker
count changes speed only. Writes a record (bench/record.py) in bench/results/.

    .venv/bin/python bench/bench_build_workers.py [--config paper-4-scenes] [--workers 1 2] [--rounds 2]

``--config`` is a preset name or a build TOML; the default is the ``paper`` preset cut to
4 scenes (2/1/1) x 2 trajectories of 24 frames (192 frames at 64 x 128), the frame size
the paper-structure build renders.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import write_record  # noqa: E402

SMALL_PAPER = """extends = "paper"
name = "paper_4_scenes"
[scenes]
count = 4
[splits]
train = 2
val = 1
test = 1
[trajectories]
count = 2
"""


def build_once(exe: Path, config: str, out: Path, workers: int) -> tuple[float, dict]:
    """Wall seconds of one build from scratch, and its manifest."""
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    subprocess.run([str(exe), "build", config, "--out", str(out), "--workers", str(workers)], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "dataset.json").read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="paper-4-scenes", help="preset name or build TOML")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--name", default="build_workers")
    ap.add_argument("--json", help="record path (default bench/results/<name>.<machine>.json)")
    args = ap.parse_args()
    exe = Path(sys.executable).with_name("panosuncg")
    walls: dict[int, list[float]] = {w: [] for w in args.workers}
    hashes: dict[int, dict] = {}
    with tempfile.TemporaryDirectory(prefix="bench_build_") as tmp:
        config = args.config
        if config == "paper-4-scenes":
            config = str(Path(tmp) / "paper_4_scenes.toml")
            Path(config).write_text(SMALL_PAPER)
        for r in range(args.rounds):
            for w in args.workers:
                wall, manifest = build_once(exe, config, Path(tmp) / "out", w)
                walls[w].append(wall)
                files = {k: v for k, v in manifest["files"].items() if not k.startswith(".")}
                hashes.setdefault(w, files)
                frames = sum(t["frames"] for t in manifest["trajectories"].values())
                print(f"round {r} workers {w}: {wall:.1f} s")
    first = args.workers[0]
    same = all(h == hashes[first] for h in hashes.values())
    med = {w: statistics.median(v) for w, v in walls.items()}
    figures = {f"workers_{w}_s": (med[w], "s") for w in args.workers}
    figures |= {f"workers_{w}_frames_per_s": (frames / med[w], "frames/s") for w in args.workers}
    figures |= {f"speedup_workers_{w}": (med[first] / med[w], "x") for w in args.workers[1:]}
    for w in args.workers:
        print(f"workers {w}: median {med[w]:.1f} s, speed-up {med[first] / med[w]:.2f}x")
    print("same files for every worker count" if same else "FILES DIFFER between worker counts")
    write_record(args.name, path=args.json,
                 what=f"`panosuncg build` of {args.config} from scratch with {args.workers} local Dask workers, "
                      "alternating; median wall time",
                 parameters={"config": args.config, "workers": args.workers, "rounds": args.rounds, "frames": frames},
                 figures=figures, data={"walls_s": walls, "same_files": same})
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
