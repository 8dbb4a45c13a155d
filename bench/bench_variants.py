"""The paper's Tables 1 and 2 on our data: every variant trained the same way, then scored.

For each variant: train (resumable; same data, budget and seed for all), predict the
test split, score it with the benchmark harness; plus the trivial reference (constant
depth, median-scaled, zero motion). Prints a Markdown leaderboard and
writes a record (bench/record.py) in bench/results/.

    .venv/bin/python bench/bench_variants.py --dataset /work/data/small --out runs/table \\
        --max-steps 1500 --set height=64 --set levels=4 --set width_mult=0.25

Re-running continues unfinished runs (``--resume``) and re-scores finished ones.
"""

from __future__ import annotations

import argparse
import re
import shutil
import tomllib
from pathlib import Path

import torch
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)

from panosuncg.models.options import VARIANTS, load_config
from panosuncg.models.predict import predict_dataset
from panosuncg.models.trainer import CHECKPOINT, Trainer
from panosuncg.scoring import leaderboard_markdown, score
from panosuncg.scoring.reference import write_constant_submission


def parse_sets(items: list[str]) -> dict:
    """``["height=64", "ssim=true"]`` -> ``{"height": 64, "ssim": True}`` (values parsed as TOML)."""
    return tomllib.loads("\n".join(items)) if items else {}


def parse_name(name: str) -> tuple[str, dict]:
    """``"full+min_reproj-ssim"`` -> ``("full", {"min_reproj": True, "ssim": False})``."""
    parts = re.split(r"([+-])", name)
    return parts[0], {key: sign == "+" for sign, key in zip(parts[1::2], parts[2::2], strict=True)}


def run_variant(name: str, args: argparse.Namespace, overrides: dict) -> Path:
    """Train (or continue) one variant; returns its run directory."""
    base, extras = parse_name(name)
    cfg = load_config(base, dataset=args.dataset, max_steps=args.max_steps, **{**overrides, **extras})
    run = args.out / name
    trainer = Trainer(cfg, run, resume=(run / CHECKPOINT).exists())
    if trainer.state["step"] < cfg.max_steps:
        summary = trainer.train(max_minutes=args.max_minutes, progress=not args.quiet)
        print(f"{name}: step {summary['step']}, loss {summary['loss']:.4f}, {summary['elapsed_s'] / 60:.1f} min", flush=True)
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--out", type=Path, default=Path("runs/table"))
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), help=f"from {VARIANTS}; 'full+automask', 'full-ssim' switch a boolean option on / off")
    ap.add_argument("--max-steps", type=int, default=1500)
    ap.add_argument("--max-minutes", type=float, default=None, help="per variant and invocation")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="config override KEY=TOML_VALUE (all variants)")
    ap.add_argument("--split", default="test")
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--name", default=None, help="record name (default variants_SPLIT)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    overrides = parse_sets(args.sets)
    reports = []
    ref = args.out / "submissions" / "constant"
    if not (ref / "meta.json").exists():  # reused, so parallel invocations can share one --out
        write_constant_submission(args.dataset, ref, split=args.split)
    reports.append(score(ref, args.dataset, split=args.split))
    for name in args.variants:
        run = run_variant(name, args, overrides)
        sub = args.out / "submissions" / name
        if sub.exists():
            shutil.rmtree(sub)
        predict_dataset(args.dataset, sub, run, split=args.split, progress=False)
        report = score(sub, args.dataset, split=args.split)
        report.method = name
        report.to_json(run / f"score_{args.split}.json")
        reports.append(report)
    print(leaderboard_markdown(reports, metric="abs_rel"))
    write_record(
        args.name or f"variants_{args.split}", path=args.json, parameters=vars(args),
        what=f"Depth and pose metrics on the {args.split} split of each training variant at {args.max_steps} steps "
             "(and the constant-depth reference)",
        figures={f"{re.sub(r'[^a-z0-9]+', '_', rep.method.lower())}_{m}": (rep.metric(m), "")
                 for rep in reports for m in ("abs_rel", "rpe_t") if rep.metric(m) is not None},
        data={"reports": {rep.method: rep.metrics for rep in reports}})


if __name__ == "__main__":
    main()
