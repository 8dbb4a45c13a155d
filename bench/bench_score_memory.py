"""Peak memory of scoring a valid submission and hostile ones (issue 24; docs/threat-model.md).

Each case is scored in a fresh subprocess (``score(..., workers=W)``), which reports its
peak resident memory (Linux VmHWM) after importing the harness (``import_mib``), after
scoring the valid submission once to load every library (``warm_mib``: the bound of
docs/threat-model.md is stated above this) and after scoring the case once more. The
ground truth is synthetic (:mod:`panosuncg.testing`), ``--height`` rows, 2
test scenes x 2 trajectories x ``--frames`` frames. Hostile cases: a two-part EXR whose
second part is 8192 x 8192 (256 MiB decoded, ~0.3 MB on disk); a zip holding a 63 MiB
comment-only ``poses.txt``; a 50 MB ``meta.json``; a ``meta.json`` nested 30000 deep::

    PYTHONPATH=$PWD .venv/bin/python bench/bench_score_memory.py --height 256 --frames 4

Writes a record (``bench/record.py``) in ``bench/results/``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)

ROOT = Path(__file__).resolve().parents[1]
CHILD = """
import json, sys
from panosuncg.scoring import score
from panosuncg.scoring.gt import load_ground_truth
from panosuncg.scoring.scoring import memory_bound
from panosuncg.errors import PanosuncgError
from panosuncg.dataset.build import peak_rss_mib
sub, gt, good, workers = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
base = peak_rss_mib()
score(good, gt, workers=workers)  # the bound is stated above a warm interpreter: every library loaded
warm = peak_rss_mib()
try:
    score(sub, gt, workers=workers)
    outcome = "scored"
except PanosuncgError as exc:
    outcome = "rejected: " + str(exc).splitlines()[-1].strip()[-120:]
print(json.dumps({"import_mib": base, "warm_mib": warm, "peak_mib": peak_rss_mib(), "outcome": outcome,
                  "bound_above_baseline_mib": memory_bound(load_ground_truth(gt), workers) / 2**20}))
"""


def _multipart(path: Path, first: np.ndarray, big: int) -> None:
    import OpenEXR

    h0, w0 = first.shape

    def part(a, name):
        h, w = a.shape
        return OpenEXR.Part({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
                             "dataWindow": ((0, 0), (w - 1, h - 1)), "displayWindow": ((0, 0), (w0 - 1, h0 - 1))},
                            {"Y": a}, name=name)

    OpenEXR.File([part(first, "depth"), part(np.zeros((big, big), np.float32), "bomb")]).write(str(path))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--height", type=int, default=256)
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--name", default=None, help="record name (default score_memory)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from panosuncg.testing import write_gt_dataset, write_submission

    tmp = Path(tempfile.mkdtemp(prefix="score-memory-"))
    try:
        gt = tmp / "gt"
        write_gt_dataset(gt, splits={"train": 0, "test": 2}, trajectories=2, frames=args.frames, height=args.height)
        good = write_submission(gt, tmp / "good")
        key = "scene_00000/traj_00"
        cases = {"valid": good}
        exr = tmp / "multipart"
        shutil.copytree(good, exr)
        f = exr / key / "depth" / "000001.npy"
        _multipart(f.with_suffix(".exr"), np.load(f), 8192)
        f.unlink()
        cases["multipart_exr_8192"] = exr
        z = tmp / "poses.zip"
        with zipfile.ZipFile(z, "w", zipfile.ZIP_DEFLATED) as zf:
            for p in sorted(good.rglob("*")):
                rel = p.relative_to(good).as_posix()
                if p.is_file() and rel != f"{key}/poses.txt":
                    zf.write(p, rel)
            zf.writestr(f"{key}/poses.txt", b"#" * (63 << 20))
        cases["zip_poses_63MiB"] = z
        meta = tmp / "meta50"
        shutil.copytree(good, meta)
        (meta / "meta.json").write_text(json.dumps({"method": "m", "depth_scale": "relative", "notes": "x" * 50_000_000}))
        cases["meta_json_50MB"] = meta
        deep = tmp / "deep"
        shutil.copytree(good, deep)
        (deep / "meta.json").write_text('{"method": "m", "depth_scale": "relative", "x": ' + "[" * 30000 + "]" * 30000 + "}")
        cases["meta_json_nested_30000"] = deep
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        figures = {}
        for name, path in cases.items():
            out = subprocess.run([sys.executable, "-c", CHILD, str(path), str(gt), str(good), str(args.workers)],
                                 capture_output=True, text=True, env=env, timeout=600)
            if out.returncode:
                raise SystemExit(out.stderr[-2000:])
            figures[name] = json.loads(out.stdout.strip().splitlines()[-1])
            print(name, figures[name])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    write_record(
        args.name or "score_memory", path=args.json, parameters=vars(args), data={"cases": figures},
        what=f"Peak resident memory of `panosuncg score` on a valid {args.height}x{2 * args.height} submission and on "
             "hostile ones (each in its own process)",
        figures={f"{k}_peak_mib": (v["peak_mib"], "MiB") for k, v in figures.items()}
        | {"bound_above_baseline_mib": (figures["valid"]["bound_above_baseline_mib"], "MiB")})

if __name__ == "__main__":
    main()
