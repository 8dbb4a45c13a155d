"""Tables 1 and 2 (Markdown) from the committed run records only, no retraining.

    PYTHONPATH=$PWD .venv/bin/python experiments/tables.py [--records experiments/records] [--out experiments/TABLES.md] [--readme README.md]

Every number comes from ``<records>/<row>/seed<N>.json`` (written by ``run.py``): the mean
over seeds and, with two or more seeds, the sample standard deviation (``mean ± sd``,
the seed count in its own column). Table 2 puts the zero-motion floor (a prediction that
never moves, on the same test trajectories) beside every RPE, at consecutive frames and
at the row's training stride; rows whose warp used (noisy) ground-truth poses are marked
``†``: their PoseNet was never trained, so their RPE is that of an untrained network. The
training table gives the steps, the wall time, the machine and the validation AbsRel at
half and at the end of training (the learning curve has flattened when these agree). The
ablation table sets each one-at-a-time ablation against
``full``; the last section compares, pair by pair, the paper's order of its rows with ours.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEPTH = (("abs_rel", "AbsRel"), ("sq_rel", "SqRel"), ("rmse", "RMSE"), ("rmse_log", "RMSElog"),
         ("delta1", "δ<1.25"), ("delta2", "δ<1.25²"), ("delta3", "δ<1.25³"))


def load_records(records: Path) -> dict[str, list[dict]]:
    """``{row: [record, ...]}`` sorted by seed; unreadable files are an error naming the file."""
    out: dict[str, list[dict]] = {}
    for path in sorted(records.glob("*/seed*.json")):
        try:
            rec = json.loads(path.read_text(encoding="utf-8"))
            out.setdefault(rec["row"], []).append(rec)
        except (OSError, ValueError, KeyError) as exc:
            raise SystemExit(f"{path}: unreadable run record ({exc})") from None
    for recs in out.values():
        recs.sort(key=lambda r: r["seed"])
    return out


def _fmt(values: list[float], digits: int) -> str:
    if not values:
        return "-"
    mean = statistics.fmean(values)
    if len(values) < 2:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def _order(rows_file: Path, present: dict) -> list[tuple[str, dict]]:
    rows = tomllib.loads(rows_file.read_text(encoding="utf-8"))["rows"] if rows_file.is_file() else {}
    known = [(k, v) for k, v in rows.items() if k in present]
    return known + [(k, {}) for k in sorted(present) if k not in rows]


def table1(recs: dict[str, list[dict]], order: list[tuple[str, dict]]) -> str:
    lines = ["| Method | seeds | " + " | ".join(n for _, n in DEPTH) + " |", "|---|---|" + "---|" * len(DEPTH)]
    refs = [r["reference"] for rs in recs.values() for r in rs if r.get("reference")]
    if refs:
        lines.append("| constant depth (reference) | - | " + " | ".join(_fmt([refs[0][k]], 3) for k, _ in DEPTH) + " |")
    for row, spec in order:
        if 1 not in spec.get("tables", [1, 2]):
            continue
        rs = recs[row]
        label = rs[0].get("label", row) + (" †" if rs[0].get("pose_gt") else "")
        cells = [_fmt([r["test"]["depth"][k] for r in rs], 3) for k, _ in DEPTH]
        lines.append(f"| {label} | {len(rs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table2(recs: dict[str, list[dict]], order: list[tuple[str, dict]]) -> str:
    head = ("| Method | seeds | stride s | RPE-T consec. (m) | zero motion | RPE-R consec. (deg) | zero motion "
            "| RPE-T @ s (m) | zero motion | RPE-R @ s (deg) | zero motion |")
    lines = [head, "|---|---|---|" + "---|" * 8]
    for row, spec in order:
        if 2 not in spec.get("tables", [1, 2]):
            continue
        rs = recs[row]
        label = rs[0].get("label", row) + (" †" if rs[0].get("pose_gt") else "")
        strides = sorted({r["test"]["pose"]["stride"]["delta"] for r in rs})
        cells = []
        for part in ("consecutive", "stride"):
            for m, d in (("rpe_t", 4), ("rpe_r", 3)):
                cells.append(_fmt([r["test"]["pose"][part][m] for r in rs], d))
                cells.append(_fmt([r["test"]["pose"]["zero_motion"][part][m] for r in rs], d))
        lines.append(f"| {label} | {len(rs)} | {'/'.join(map(str, strides))} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _val_at(curve: list[dict], frac: float) -> float | None:
    if not curve:
        return None
    target = frac * curve[-1]["step"]
    return min(curve, key=lambda p: abs(p["step"] - target))["abs_rel"]


def training_table(recs: dict[str, list[dict]], order: list[tuple[str, dict]]) -> str:
    lines = ["| Method | seeds | steps | wall time per seed (h) | machine | val AbsRel at 1/2 | val AbsRel at end |", "|---|---|---|---|---|---|---|"]
    for row, _ in order:
        rs = recs[row]
        steps = sorted({r["train"]["step"] for r in rs if r["train"].get("step") is not None})
        hours = [r["train"]["elapsed_s"] / 3600 for r in rs if r["train"].get("elapsed_s") is not None]
        machines = sorted({r["machine"].get("gpu") or r["machine"].get("cpu", "?") for r in rs})
        half = [v for r in rs if (v := _val_at(r.get("val_curve", []), 0.5)) is not None]
        end = [v for r in rs if (v := _val_at(r.get("val_curve", []), 1.0)) is not None]
        lines.append(f"| {rs[0].get('label', row)} | {len(rs)} | {'/'.join(map(str, steps)) or '-'} | {_fmt(hours, 2)} | "
                     f"{'; '.join(machines)} | {_fmt(half, 3)} | {_fmt(end, 3)} |")
    return "\n".join(lines)


def ablation_table(recs: dict[str, list[dict]], order: list[tuple[str, dict]], base: str = "full") -> str:
    """One-at-a-time ablations against ``base``: each row's seed mean and its difference from
    ``base``'s seed mean (AbsRel; RPE-T and RPE-R at consecutive frames; positive = worse
    without the departure), and which of the three lie outside the range of ``base``'s own
    seeds for every seed of the row, on the same side (with one seed: that seed outside; a
    mean just outside while one seed is inside says nothing). The paper-faithful row (every
    departure off) closes the table."""
    if base not in recs:
        return f"(no records of `{base}` yet)"
    metrics = ((lambda r: r["test"]["depth"]["abs_rel"], 3, "AbsRel"),
               (lambda r: r["test"]["pose"]["consecutive"]["rpe_t"], 4, "RPE-T"),
               (lambda r: r["test"]["pose"]["consecutive"]["rpe_r"], 3, "RPE-R"))
    ref = [[get(r) for r in recs[base]] for get, _, _ in metrics]
    lines = ["| row | seeds | AbsRel | Δ | RPE-T consec. (m) | Δ | RPE-R consec. (deg) | Δ | every seed outside the "
             f"range of {base}'s {len(recs[base])} seeds |", "|---|---|---|---|---|---|---|---|---|"]
    base_cells = [c for v, (_, d, _) in zip(ref, metrics, strict=True) for c in (_fmt(v, d), "")]
    ranges = ", ".join(f"{name} {min(v):.{d}f}-{max(v):.{d}f}" for v, (_, d, name) in zip(ref, metrics, strict=True))
    lines.append(f"| {recs[base][0].get('label', base)} (all departures on) | {len(recs[base])} | "
                 + " | ".join(base_cells) + f" | range: {ranges} |")
    rows = [k for k, spec in order if spec.get("group") == "ablation" and k != base]
    rows += [k for k in ("paper",) if k in recs]
    for row in rows:
        rs = recs[row]
        cells, outside = [], []
        for (get, d, name), base_vals in zip(metrics, ref, strict=True):
            vals = [get(r) for r in rs]
            m = statistics.fmean(vals)
            cells += [_fmt(vals, d), f"{round(m - statistics.fmean(base_vals), d) + 0.0:+.{d}f}"]
            if all(v < min(base_vals) for v in vals) or all(v > max(base_vals) for v in vals):
                outside.append(name)
        lines.append(f"| {rs[0].get('label', row)} | {len(rs)} | " + " | ".join(cells) + f" | {', '.join(outside) or '-'} |")
    return "\n".join(lines)


# The paper's published figures (ACCV 2018, Tables 1 and 2), only to compare orderings.
PAPER_ABS_REL = {"full": 0.337, "no_pose_consistency": 0.418, "equi": 0.395, "pose_gt": 0.254, "noisy_pose_gt": 0.283}
PAPER_RPE = {"full": (6.98, 0.025), "no_pose_consistency": (7.37, 0.039), "single_pose": (7.49, 0.026), "equi": (7.06, 0.025)}


def _rel(a: float, b: float) -> str:
    return "<" if a < b else (">" if a > b else "=")


def ordering(recs: dict[str, list[dict]]) -> str:
    """Every pair of rows the paper and these records both have: the paper's order of the
    two (AbsRel; RPE-R and RPE-T at consecutive frames) against ours (seed means), whether
    they agree, and whether our means differ by more than the two sample sds together
    ("-" while a row has one seed). The paper's ties are listed, not judged."""
    def mean(row: str, get) -> float:
        return statistics.fmean(get(r) for r in recs[row])

    def apart(a: str, b: str, get) -> str:
        if min(len(recs[a]), len(recs[b])) < 2:
            return "-"
        sd = statistics.stdev(get(r) for r in recs[a]) + statistics.stdev(get(r) for r in recs[b])
        return "yes" if abs(mean(a, get) - mean(b, get)) > sd else "no"

    metrics = [("AbsRel", PAPER_ABS_REL, lambda v: v, lambda r: r["test"]["depth"]["abs_rel"], 3),
               ("RPE-R", PAPER_RPE, lambda v: v[0], lambda r: r["test"]["pose"]["consecutive"]["rpe_r"], 3),
               ("RPE-T", PAPER_RPE, lambda v: v[1], lambda r: r["test"]["pose"]["consecutive"]["rpe_t"], 4)]
    lines = ["| metric | rows A, B | paper | ours (seed means) | same order | apart by > sd A + sd B |",
             "|---|---|---|---|---|---|"]
    for name, paper, pick, get, digits in metrics:
        rows = [k for k in paper if k in recs]
        for i, a in enumerate(rows):
            for b in rows[i + 1:]:
                pa, pb, oa, ob = pick(paper[a]), pick(paper[b]), mean(a, get), mean(b, get)
                same = "tie in the paper" if pa == pb else ("yes" if _rel(pa, pb) == _rel(oa, ob) else "**no**")
                lines.append(f"| {name} | {a}, {b} | {pa:g} {_rel(pa, pb)} {pb:g} | {oa:.{digits}f} {_rel(oa, ob)} {ob:.{digits}f} | {same} "
                             f"| {apart(a, b, get)} |")
    return "\n".join(lines) if len(lines) > 2 else "(no two rows of the paper's tables have records yet)"


def readme_table(recs: dict[str, list[dict]], order: list[tuple[str, dict]]) -> str:
    """The main rows in brief for README: AbsRel, δ<1.25 and consecutive-frame RPE, with the
    constant-depth / zero-motion reference first."""
    lines = ["| Method | seeds | AbsRel | δ<1.25 | RPE-T (m) | RPE-R (°) |", "|---|---|---|---|---|---|"]
    any_rec = next(r for rs in recs.values() for r in rs)
    zero = any_rec["test"]["pose"]["zero_motion"]["consecutive"]
    lines.append(f"| constant depth, zero motion | - | {any_rec['reference']['abs_rel']:.3f} | "
                 f"{any_rec['reference']['delta1']:.3f} | {zero['rpe_t']:.4f} | {zero['rpe_r']:.2f} |")
    for row, spec in order:
        if spec.get("group") != "main":
            continue
        rs = recs[row]
        label = rs[0].get("label", row) + (" †" if rs[0].get("pose_gt") else "")
        cells = [_fmt([r["test"]["depth"]["abs_rel"] for r in rs], 3), _fmt([r["test"]["depth"]["delta1"] for r in rs], 3),
                 _fmt([r["test"]["pose"]["consecutive"]["rpe_t"] for r in rs], 4),
                 _fmt([r["test"]["pose"]["consecutive"]["rpe_r"] for r in rs], 2)]
        lines.append(f"| {label} | {len(rs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


README_MARK = re.compile(r"(<!-- experiments:table:readme:begin -->\n)(.*?)(<!-- experiments:table:readme:end -->)", re.S)


def update_readme(text: str, records: Path, rows_file: Path = HERE / "rows.toml") -> str:
    """``text`` with the block between the README markers replaced by :func:`readme_table`."""
    recs = load_records(records)
    block = readme_table(recs, _order(rows_file, recs)) + "\n"
    return README_MARK.sub(lambda m: m.group(1) + block + m.group(3), text)


def render(records: Path, rows_file: Path = HERE / "rows.toml") -> str:
    recs = load_records(records)
    if not recs:
        raise SystemExit(f"{records}: no run records (experiments/run.py writes them)")
    order = _order(rows_file, recs)
    return "\n\n".join([
        "## Table 1: depth on the test split (median-scaled)", table1(recs, order),
        "## Table 2: relative pose error on the test split", table2(recs, order),
        "† the warp used (noisy) ground-truth poses: PoseNet was not trained, its RPE is an untrained network's.",
        "## Training", training_table(recs, order),
        "## Ablations: what each departure buys",
        "Each row switches one departure of `full` back to the paper's choice (docs/design/baseline.md lists them); "
        "Δ is its seed mean minus full's (positive: worse without the departure).",
        ablation_table(recs, order),
        "## Orderings against the paper",
        "Lower is better for all three. The paper's numbers are its Tables 1 and 2 (PanoSUNCG, full resolution); "
        "only the order of two rows is compared, not the values. The last column asks whether our two means "
        "differ by more than their sample sds together: a rough guide with 2-3 seeds, not a test.",
        ordering(recs),
    ]) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--records", type=Path, default=HERE / "records")
    ap.add_argument("--rows", type=Path, default=HERE / "rows.toml")
    ap.add_argument("--out", type=Path, help="write the Markdown here (default: stdout)")
    ap.add_argument("--readme", type=Path, help="also refresh the results block of this README")
    args = ap.parse_args(argv)
    text = render(args.records, args.rows)
    if args.readme:
        args.readme.write_text(update_readme(args.readme.read_text(encoding="utf-8"), args.records, args.rows),
                               encoding="utf-8")
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
