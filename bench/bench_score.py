"""Scoring speed: ``panosuncg.scoring.score`` against a straightforward per-image loop, in one run.

    .venv/bin/python bench/bench_score.py [--frames 4000] [--unique 200] [--height 512] [--workers N]

Writes a synthetic test split of ``--frames`` frames at H x 2H (10 scenes x 4
trajectories by default) and a relative-scale submission (.npy), times

* ``naive``: one frame after another, read the EXR and the .npy, mask, median-scale,
  clamp, and the seven Table 1 metrics on the masked pixels (the monodepth2 /
  SfMLearner ``compute_errors`` style, without validation, extras or poses);
* ``panosuncg``: ``score(...)`` with everything: zip-safe opening, validation of
  every file, pixel checks, the 24 per-image depth metrics, breakdowns, RPE/ATE;

checks that the seven shared metrics agree, prints both times and their ratio, and
deletes the data. To keep generation time small, ``--unique`` distinct frames are made:
the ground truth's are hard-linked under all ``--frames`` names, the submission's copied
(``score`` refuses hard-linked submission files; 8.4 GB at the defaults). Every frame is
still opened, decoded and scored separately; reads come from the page cache.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)

from panosuncg.fileio import read_depth_exr, write_depth_exr, write_json
from panosuncg.geometry import write_tum
from panosuncg.scoring import score
from panosuncg.testing import synthetic_depth, synthetic_poses

MIN_DEPTH, MAX_DEPTH = 1e-3, 10.0


def build(root: Path, frames: int, unique: int, height: int, scenes: int, trajs: int) -> None:
    """GT dataset (``unique`` distinct frames, hard-linked) and submission (copies) under ``root``."""
    pool = root / "pool"
    pool.mkdir(parents=True)
    rng = np.random.default_rng(0)
    scales = rng.uniform(0.5, 2.0, unique).astype(np.float32)

    def one(i: int) -> None:
        g = synthetic_depth(height, 2 * height, i, seed=1)
        write_depth_exr(pool / f"{i}.exr", g)
        noise = np.exp(0.15 * np.random.default_rng([2, i]).standard_normal(g.shape)).astype(np.float32)
        np.save(pool / f"{i}.npy", (np.where(g > 0, g, 1) * noise * scales[i]).astype(np.float32))

    with ThreadPoolExecutor(2) as ex:
        list(ex.map(one, range(unique)))
    per = frames // (scenes * trajs)
    assert per * scenes * trajs == frames, "--frames must be a multiple of scenes x trajectories"
    table, n = {}, 0
    write_json(root / "sub" / "meta.json", {"method": "bench", "depth_scale": "relative"})
    for s in range(scenes):
        for t in range(trajs):
            key = f"scene_{s:05d}/traj_{t:02d}"
            table[key] = {"frames": per, "height": height, "width": 2 * height, "camera": "equirect"}
            T = synthetic_poses(per, seed=s * 10 + t)
            write_tum(root / "gt" / key / "poses.txt", np.arange(per) / 10, T)
            write_tum(root / "sub" / key / "poses.txt", np.arange(per) / 10, T)
            for d in ("gt", "sub"):
                (root / d / key / "depth").mkdir(parents=True, exist_ok=True)
            for i in range(per):
                os.link(pool / f"{n % unique}.exr", root / "gt" / key / "depth" / f"{i:06d}.exr")
                shutil.copyfile(pool / f"{n % unique}.npy", root / "sub" / key / "depth" / f"{i:06d}.npy")
                n += 1
    splits = {"train": [], "val": [], "test": [f"scene_{s:05d}" for s in range(scenes)]}
    write_json(root / "gt" / "dataset.json", {"schema": 1, "splits": splits, "trajectories": table, "files": {}})


def compute_errors(gt: np.ndarray, pred: np.ndarray) -> tuple[float, ...]:
    """The usual per-image evaluation function (masked 1-D arrays in, seven numbers out)."""
    thresh = np.maximum(gt / pred, pred / gt)
    a1 = (thresh < 1.25).mean()
    a2 = (thresh < 1.25**2).mean()
    a3 = (thresh < 1.25**3).mean()
    rmse = np.sqrt(((gt - pred) ** 2).mean())
    rmse_log = np.sqrt(((np.log(gt) - np.log(pred)) ** 2).mean())
    abs_rel = np.mean(np.abs(gt - pred) / gt)
    sq_rel = np.mean(((gt - pred) ** 2) / gt)
    return abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3


def naive(root: Path, table: dict) -> dict[str, float]:
    errors = []
    for key in sorted(table):
        for i in range(table[key]["frames"]):
            gt = read_depth_exr(root / "gt" / key / "depth" / f"{i:06d}.exr")
            pred = np.load(root / "sub" / key / "depth" / f"{i:06d}.npy")
            mask = (gt > MIN_DEPTH) & (gt <= MAX_DEPTH)
            gt, pred = gt[mask], pred[mask]
            pred = pred * (np.median(gt) / np.median(pred))
            pred = np.clip(pred, MIN_DEPTH, MAX_DEPTH)
            errors.append(compute_errors(gt, pred))
    mean = np.mean(np.array(errors, dtype=np.float64), axis=0)
    return dict(zip(("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3"), mean, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=4000)
    ap.add_argument("--unique", type=int, default=200)
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--scenes", type=int, default=10)
    ap.add_argument("--trajectories", type=int, default=4)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--dir", default=tempfile.gettempdir())
    ap.add_argument("--name", default=None, help="record name (default score_FRAMES)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    du = shutil.disk_usage(args.dir)
    need = (args.unique + args.frames) * (4 * args.height * 2 * args.height) + (256 << 20)
    print(f"disk free in {args.dir}: {du.free / 2**30:.1f} GiB, need about {need / 2**30:.2f} GiB")
    if du.free < 2 * need:
        raise SystemExit("not enough disk space")
    root = Path(tempfile.mkdtemp(prefix="panosuncg-bench-score-", dir=args.dir))
    try:
        t = time.perf_counter()
        build(root, args.frames, args.unique, args.height, args.scenes, args.trajectories)
        print(f"built {args.frames} frames ({args.unique} distinct) at {args.height}x{2 * args.height} in {time.perf_counter() - t:.1f} s")
        table = __import__("json").loads((root / "gt" / "dataset.json").read_text())["trajectories"]

        load0 = os.getloadavg()[0]
        t, c = time.perf_counter(), time.process_time()
        ref = naive(root, table)
        t_naive, c_naive = time.perf_counter() - t, time.process_time() - c
        t, c = time.perf_counter(), time.process_time()
        report = score(root / "sub", root / "gt", workers=args.workers)
        t_ours, c_ours = time.perf_counter() - t, time.process_time() - c
        load1 = os.getloadavg()[0]

        ours = report.depth["metrics"]
        for k, v in ref.items():
            assert abs(ours[k] - v) <= 1e-4 * abs(v) + 1e-7, (k, ours[k], v)
        f = args.frames
        print(f"naive per-image loop : wall {t_naive:7.1f} s, CPU {c_naive:7.1f} s  ({1e3 * t_naive / f:.1f} ms/frame; 7 metrics, no checks)")
        print(f"panosuncg score      : wall {t_ours:7.1f} s, CPU {c_ours:7.1f} s  ({1e3 * t_ours / f:.1f} ms/frame; validation, 24 metrics, poses)")
        print(f"ratio naive / panosuncg: wall {t_naive / t_ours:.2f}x, CPU {c_naive / c_ours:.2f}x  (load average {load0:.1f} before, {load1:.1f} after)")
        if f != 4000:
            print(f"linear extrapolation to 4000 frames: naive {t_naive * 4000 / f:.1f} s, panosuncg {t_ours * 4000 / f:.1f} s")
        print("seven Table 1 metrics agree to 1e-4:", ", ".join(f"{k} {v:.4f}" for k, v in ref.items()))
        write_record(
            args.name or f"score_{f}", path=args.json, parameters=vars(args),
            what=f"`panosuncg score` of {f} frames at {args.height}x{2 * args.height} (validation, 24 metrics, poses) "
                 "against a naive per-image loop of the seven Table 1 metrics, on the same files",
            figures={"score_s": (t_ours, "s"), "score_cpu_s": (c_ours, "s"), "naive_s": (t_naive, "s"),
                     "naive_over_score": (t_naive / t_ours, "x")},
            data={"loadavg_before_after": [load0, load1], "metrics": ref})
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
