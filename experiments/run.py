"""One row of issue 22's tables per command: train each seed, predict the test split, score,
and write a small run record (JSON, with the validation learning curve) to be committed.

    PYTHONPATH=$PWD .venv/bin/python experiments/run.py full --seeds 0 1 2 --build

Rows and their defaults (dataset, steps, validation cadence, seeds) are in
``experiments/rows.toml``. Training is resumable: re-running a row continues unfinished
seeds under ``--runs`` (checkpoints stay there, never in the repository) and re-scores
finished ones. Records go to ``experiments/records/<row>/seed<N>.json`` (+ the learning
curve as ``seed<N>_val.csv``); ``experiments/tables.py`` makes Tables 1 and 2 from them.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import torch

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from evaluate import pose_scores  # noqa: E402

sys.path.insert(0, str(HERE.parent / "bench"))
from machine import machine_info  # noqa: E402  (bench/machine.py)

from panosuncg.errors import PanosuncgError  # noqa: E402
from panosuncg.fileio import read_json, sha256_file, write_json  # noqa: E402
from panosuncg.models.options import dump_config, load_config  # noqa: E402
from panosuncg.models.predict import predict_dataset  # noqa: E402
from panosuncg.models.trainer import Trainer  # noqa: E402
from panosuncg.scoring import score  # noqa: E402
from panosuncg.scoring.reference import write_constant_submission  # noqa: E402

DEPTH_METRICS = ("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3")


def load_rows(path: Path = HERE / "rows.toml") -> tuple[dict, dict]:
    """``(defaults, rows)`` of the rows file."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    return data.get("defaults", {}), data["rows"]


def _commit() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=HERE, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def _machine() -> dict:
    """bench/machine.py's record of the CPU, plus torch's threads, version and GPU."""
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else None
    return {**machine_info(), "threads": torch.get_num_threads(), "gpu": gpu, "torch": torch.__version__}


def ensure_dataset(dataset: Path, build: bool) -> None:
    if (dataset / "dataset.json").is_file():
        return
    if not build:
        raise PanosuncgError("dataset not built; pass --build or run `panosuncg build paper --out ...`", dataset)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "panosuncg", "build", "paper", "--out", str(dataset)], check=True)
    print(f"built {dataset} in {time.perf_counter() - t0:.0f} s")


def reference_scores(dataset: Path, runs: Path) -> dict:
    """Constant-depth / zero-motion reference on the test split (cached under ``runs``)."""
    cache = runs / "reference.json"
    if cache.is_file() and read_json(cache).get("dataset") == str(dataset):
        return read_json(cache)
    runs.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=runs, prefix="reference_") as tmp:  # two rows may score it at once
        sub = Path(tmp) / "submission"
        write_constant_submission(dataset, sub, "test")
        rep = score(sub, dataset, "test")
    out = {"dataset": str(dataset), "depth": {k: rep.depth["metrics"][k] for k in DEPTH_METRICS}}
    write_json(cache, out)
    return out


def _read_curve(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: (int(v) if k == "step" else float(v)) for k, v in row.items()} for row in csv.DictReader(f)]


def _parse_set(item: str) -> tuple[str, object]:
    """``"threads=1"`` -> ``("threads", 1)``: the value as a TOML value (configs are typed
    strictly), else as a bare string (``decoder=deconv``)."""
    key, value = item.split("=", 1)
    try:
        return key, tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return key, value


def run_seed(row: str, spec: dict, defaults: dict, seed: int, args: argparse.Namespace) -> dict:
    """Train (or continue), predict, score one seed of ``row``; returns its record (also written)."""
    dataset = Path(args.dataset or defaults["dataset"]).resolve()
    runs = Path(args.runs).resolve()
    run_dir = runs / row / f"seed{seed}"
    overrides = {
        "dataset": str(dataset),
        "seed": seed,
        "max_steps": args.max_steps or defaults.get("max_steps"),
        "val_every": defaults.get("val_every", 0),
        "val_items": defaults.get("val_items", 64),
        "device": args.device,
        "out_dir": str(run_dir),
    }
    cfg = load_config(spec["config"], **overrides)
    if args.set:
        cfg = load_config(spec["config"], **overrides, **dict(_parse_set(kv) for kv in args.set))
    reuse = spec.get("reuse")  # prediction-only rows (e.g. no forward/backward averaging) reuse a trained row
    model_dir = runs / reuse / f"seed{seed}" if reuse else run_dir
    summary = None
    if not reuse:
        trainer = Trainer(cfg, run_dir, resume=True)
        summary = trainer.train(max_minutes=args.max_minutes, progress=not args.quiet)
        if summary["stopped"] != "max_steps":
            print(f"{row} seed {seed}: stopped by the time budget at step {summary['step']}; re-run to continue")
            return {}
    sub = run_dir / "submission"
    shutil.rmtree(sub, ignore_errors=True)
    t0 = time.perf_counter()
    predict_dataset(dataset, sub, model_dir, "test", device=args.device, progress=not args.quiet, fb_average=cfg.fb_average)
    predict_s = time.perf_counter() - t0
    rep = score(sub, dataset, "test")
    manifest = read_json(dataset / "dataset.json")
    trained = read_json(model_dir / "summary.json") if (model_dir / "summary.json").is_file() else {}
    if summary is not None:
        trained = {**summary, "steps_per_s": summary["step"] / max(summary["elapsed_s"], 1e-9)}
        write_json(run_dir / "summary.json", trained)
    record = {
        "schema": 1,
        "row": row,
        "label": spec.get("label", row),
        "group": spec.get("group"),
        "pose_gt": bool(spec.get("pose_gt", False)),
        "seed": seed,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "commit": _commit(),
        "machine": _machine(),
        "config": cfg.model_dump(mode="json"),
        "dataset": {"path": str(dataset), "name": manifest.get("config", {}).get("name"), "split": "test",
                    "trajectories": rep.dataset.get("trajectories"), "frames": rep.depth.get("frames_scored"),
                    "manifest_sha256": sha256_file(dataset / "dataset.json")},
        "train": {k: trained.get(k) for k in ("step", "elapsed_s", "steps_per_s", "stopped")},
        "predict_s": predict_s,
        "val_curve": _read_curve(model_dir / "val_log.csv"),
        "test": {
            "depth": {k: rep.depth["metrics"][k] for k in DEPTH_METRICS},
            "pose": pose_scores(sub, dataset, "test", cfg.stride),
            "harness_pose": {k: rep.pose["metrics"][k] for k in ("rpe_t", "rpe_r", "ate")},
        },
        "reference": reference_scores(dataset, runs)["depth"],
    }
    out = Path(args.records) / row
    write_json(out / f"seed{seed}.json", record)
    if (model_dir / "val_log.csv").is_file():
        shutil.copyfile(model_dir / "val_log.csv", out / f"seed{seed}_val.csv")
    (run_dir / "config_used.toml").write_text(dump_config(cfg))
    return record


def main(argv: list[str] | None = None) -> int:
    defaults, rows = load_rows()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("row", choices=sorted(rows), help="a row of experiments/rows.toml")
    ap.add_argument("--seeds", type=int, nargs="+", help=f"default {defaults.get('seeds')}")
    ap.add_argument("--dataset", help=f"default {defaults.get('dataset')}")
    ap.add_argument("--build", action="store_true", help="build the `paper` preset into --dataset if it is missing")
    ap.add_argument("--max-steps", type=int, help=f"default {defaults.get('max_steps')}")
    ap.add_argument("--max-minutes", type=float, help="wall-clock budget per seed and invocation (re-run to continue)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a top-level config key")
    ap.add_argument("--device", default="auto")
    ap.add_argument("--runs", default="runs/exp", help="checkpoints and submissions (not committed)")
    ap.add_argument("--records", default=str(HERE / "records"))
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    spec = rows[args.row]
    ensure_dataset(Path(args.dataset or defaults["dataset"]), args.build)
    for seed in args.seeds or defaults.get("seeds", [0]):
        rec = run_seed(args.row, spec, defaults, seed, args)
        if rec:
            d, p = rec["test"]["depth"], rec["test"]["pose"]
            print(f"{args.row} seed {seed}: abs_rel {d['abs_rel']:.4f}  rpe_t {p['consecutive']['rpe_t']:.4f} m "
                  f"rpe_r {p['consecutive']['rpe_r']:.3f} deg (zero motion {p['zero_motion']['consecutive']['rpe_r']:.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
