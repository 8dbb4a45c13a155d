"""Ship one trained seed as the package's baseline weights, only if it earns it (issue 22).

    PYTHONPATH=$PWD .venv/bin/python experiments/ship.py full --seed 0

The seed must beat the constant-depth / zero-motion reference on all seven depth metrics
and on both RPE-T and RPE-R (consecutive frames, as the harness scores them) twice: on the
paper preset's test split (from its run record, ``experiments/records/<row>/seed<N>.json``)
and on ``panosuncg demo``'s ``tiny`` test split (the demo is run with the candidate). If it
does, ``model.safetensors`` and ``model.toml`` of its run directory become
``panosuncg/weights/full.safetensors`` and ``full.toml``, and the checks, the command and
the commit go to ``experiments/records/shipped.json``. Otherwise nothing is copied and the
failed checks are listed (exit status 1).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
WEIGHTS = HERE.parent / "panosuncg" / "weights"

from panosuncg.fileio import read_json, write_json  # noqa: E402
from panosuncg.scoring.metrics import higher_is_better  # noqa: E402

DEPTH_METRICS = ("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3")


def compare(ours: dict[str, float], ref: dict[str, float]) -> list[dict]:
    """One check per metric: ``{"metric", "ours", "reference", "passed"}`` (strictly better)."""
    out = []
    for name in (*DEPTH_METRICS, "rpe_t", "rpe_r"):
        a, b = float(ours[name]), float(ref[name])
        out.append({"metric": name, "ours": a, "reference": b, "passed": a > b if higher_is_better(name) else a < b})
    return out


def record_checks(record: dict) -> list[dict]:
    """The paper test split's checks from a run record (pose at consecutive frames)."""
    pose = record["test"]["pose"]
    ours = {**record["test"]["depth"], **{k: pose["consecutive"][k] for k in ("rpe_t", "rpe_r")}}
    ref = {**record["reference"], **{k: pose["zero_motion"]["consecutive"][k] for k in ("rpe_t", "rpe_r")}}
    return compare(ours, ref)


def demo_checks(run_dir: Path, out: Path) -> list[dict]:
    """Run ``panosuncg demo`` with the candidate and compare its two reports."""
    from panosuncg.demo import run_demo

    run_demo(out, checkpoint=run_dir, echo=lambda *a: None)
    reports = {n: read_json(out / f"report_{n}.json") for n in ("baseline", "reference")}

    def flat(rep: dict) -> dict:
        return {**rep["depth"]["metrics"], **{k: rep["pose"]["metrics"][k] for k in ("rpe_t", "rpe_r")}}

    return compare(flat(reports["baseline"]), flat(reports["reference"]))


def _print(title: str, checks: list[dict]) -> None:
    print(title)
    for c in checks:
        print(f"  {c['metric']:<9} ours {c['ours']:.4f}  reference {c['reference']:.4f}  {'ok' if c['passed'] else 'FAILS'}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("row", help="a row of experiments/rows.toml (normally `full`)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--runs", default="runs/exp", help="run directories (as experiments/run.py --runs)")
    ap.add_argument("--records", default=str(HERE / "records"))
    ap.add_argument("--demo-out", default="runs/ship_demo", help="where the candidate's demo is run")
    args = ap.parse_args(argv)
    run_dir = Path(args.runs) / args.row / f"seed{args.seed}"
    record_path = Path(args.records) / args.row / f"seed{args.seed}.json"
    for p in (run_dir / "model.safetensors", run_dir / "model.toml", record_path):
        if not p.is_file():
            print(f"{p}: missing (train and score the seed first: experiments/run.py {args.row} --seeds {args.seed})",
                  file=sys.stderr)
            return 2
    record = read_json(record_path)
    checks = {"paper_test": record_checks(record), "demo_tiny": demo_checks(run_dir, Path(args.demo_out))}
    _print(f"{record_path} (paper preset, test split):", checks["paper_test"])
    _print("panosuncg demo (tiny preset, test split):", checks["demo_tiny"])
    failed = [f"{k}:{c['metric']}" for k, cs in checks.items() for c in cs if not c["passed"]]
    if failed:
        print(f"not shipped: fails {', '.join(failed)}", file=sys.stderr)
        return 1
    shutil.copyfile(run_dir / "model.safetensors", WEIGHTS / "full.safetensors")
    shutil.copyfile(run_dir / "model.toml", WEIGHTS / "full.toml")
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=HERE).stdout.strip()
    write_json(Path(args.records) / "shipped.json", {
        "row": args.row, "seed": args.seed, "record": str(record_path.relative_to(HERE)),
        "train_command": record["command"], "train_commit": record["commit"], "ship_commit": commit or None,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]), "checks": checks,
    })
    print(f"shipped {run_dir} as {WEIGHTS / 'full.safetensors'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
