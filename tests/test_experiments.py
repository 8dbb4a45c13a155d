"""experiments/: the table script on synthetic run records, and the stride RPE helper."""

import importlib.util
import json
import shutil
import statistics
import sys
from pathlib import Path

import numpy as np
import pytest

from panosuncg.geometry import level_camera_rotation, make_pose

EXP = Path(__file__).resolve().parents[1] / "experiments"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"experiments_{name}", EXP / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(EXP))
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(EXP))
    return mod


DEPTH = ("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3")


def _record(row: str, seed: int, abs_rel: float, rpe_r: float, pose_gt: bool = False, stride: int = 3) -> dict:
    part = lambda d, t, r: {"delta": d, "pairs": 10, "rpe_t": t, "rpe_r": r}  # noqa: E731
    return {
        "schema": 1, "row": row, "label": row.upper(), "pose_gt": pose_gt, "seed": seed,
        "machine": {"cpu": "TestCPU", "gpu": None},
        "train": {"step": 100, "elapsed_s": 3600.0 * (1 + seed), "stopped": "max_steps"},
        "val_curve": [{"step": 50, "abs_rel": 0.5}, {"step": 100, "abs_rel": abs_rel + 0.01}],
        "test": {
            "depth": {k: abs_rel if k == "abs_rel" else 0.5 for k in DEPTH},
            "pose": {
                "consecutive": part(1, 0.01, rpe_r),
                "stride": part(stride, 0.03, 3 * rpe_r),
                "zero_motion": {"consecutive": part(1, 0.1, 2.25), "stride": part(stride, 0.3, 6.75)},
            },
        },
        "reference": {k: 0.9 for k in DEPTH},
    }


def test_tables_from_records_only(tmp_path):
    tables = _load("tables")
    vals = {"full": [0.20, 0.22, 0.27], "pose_gt": [0.15]}
    for row, absrels in vals.items():
        for seed, a in enumerate(absrels):
            rec = _record(row, seed, a, 1.0 + seed, pose_gt=row == "pose_gt")
            (tmp_path / row).mkdir(exist_ok=True)
            (tmp_path / row / f"seed{seed}.json").write_text(json.dumps(rec))
    md = tables.render(tmp_path, EXP / "rows.toml")
    t1 = md.split("## Table 2")[0]
    full_line = next(line for line in t1.splitlines() if line.startswith("| FULL |"))
    mean, sd = statistics.fmean(vals["full"]), statistics.stdev(vals["full"])
    assert f"| 3 | {mean:.3f} ± {sd:.3f} |" in full_line
    assert "| constant depth (reference) | - | 0.900 |" in t1
    assert "| POSE_GT † | 1 | 0.150 |" in t1  # one seed: no spread; PoseGT rows marked
    t2 = md.split("## Table 2")[1].split("## Training")[0]
    line = next(line for line in t2.splitlines() if line.startswith("| FULL |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    # seeds, stride, then each RPE with its zero-motion floor beside it: consecutive, then at the stride
    assert cells[1:4] == ["3", "3", "0.0100 ± 0.0000"] and cells[4] == "0.1000 ± 0.0000"
    assert cells[5] == "2.000 ± 1.000" and cells[6] == "2.250 ± 0.000"
    assert cells[9] == "6.000 ± 3.000" and cells[10] == "6.750 ± 0.000"
    assert "| POSE_GT † |" in t2 and "PoseNet was not trained" in md
    train = md.split("## Training")[1]
    assert "TestCPU" in train and "| 100 | 2.00 ± 1.00 |" in train
    # a record that does not parse is named
    (tmp_path / "full" / "seed9.json").write_text("{")
    with pytest.raises(SystemExit, match="seed9.json"):
        tables.render(tmp_path, EXP / "rows.toml")


def test_orderings_against_the_paper_are_computed_from_the_records(tmp_path):
    tables = _load("tables")
    for row, abs_rel, rpe_r in (("full", 0.30, 2.0), ("equi", 0.25, 3.0), ("pose_gt", 0.20, 9.0)):
        (tmp_path / row).mkdir()
        (tmp_path / row / "seed0.json").write_text(json.dumps(_record(row, 0, abs_rel, rpe_r, pose_gt=row == "pose_gt")))
    md = tables.render(tmp_path, EXP / "rows.toml").split("## Orderings against the paper")[1]
    # the paper: full 0.337 < equi 0.395; ours 0.300 > 0.250, so they disagree
    assert "| AbsRel | full, equi | 0.337 < 0.395 | 0.300 > 0.250 | **no** | - |" in md
    assert "| AbsRel | full, pose_gt | 0.337 > 0.254 | 0.300 > 0.200 | yes | - |" in md
    assert "| RPE-R | full, equi | 6.98 < 7.06 | 2.000 < 3.000 | yes | - |" in md
    assert "| RPE-T | full, equi | 0.025 = 0.025 | 0.0100 = 0.0100 | tie in the paper | - |" in md
    assert "pose_gt" not in md.split("| RPE-R")[1]  # not in the paper's Table 2
    # second seeds: full 0.30/0.32 (sd 0.014) against equi 0.25/0.26 (sd 0.007) are apart;
    # against pose_gt 0.20/0.40 (sd 0.14) they are not
    for row, abs_rel in (("full", 0.32), ("equi", 0.26), ("pose_gt", 0.40)):
        (tmp_path / row / "seed1.json").write_text(json.dumps(_record(row, 1, abs_rel, 2.0, pose_gt=row == "pose_gt")))
    md = tables.render(tmp_path, EXP / "rows.toml").split("## Orderings against the paper")[1]
    assert "| AbsRel | full, equi | 0.337 < 0.395 | 0.310 > 0.255 | **no** | yes |" in md
    assert "| AbsRel | full, pose_gt | 0.337 > 0.254 | 0.310 > 0.300 | yes | no |" in md


def test_ablation_table_sets_each_ablation_against_full(tmp_path):
    tables = _load("tables")
    for row, seed, abs_rel, rpe_r in (("full", 0, 0.20, 1.0), ("full", 1, 0.22, 1.2), ("abl_l1", 0, 0.30, 1.1),
                                      ("abl_relu", 0, 0.21, 2.0), ("paper", 0, 0.40, 0.5)):
        (tmp_path / row).mkdir(exist_ok=True)
        (tmp_path / row / f"seed{seed}.json").write_text(json.dumps(_record(row, seed, abs_rel, rpe_r)))
    md = tables.render(tmp_path, EXP / "rows.toml").split("## Ablations")[1].split("## Orderings")[0]
    lines = [line for line in md.splitlines() if line.startswith("| ")]
    assert lines[1].startswith("| FULL (all departures on) | 2 | 0.210 ± 0.014 |")
    assert "range: AbsRel 0.200-0.220" in lines[1]
    # Δ = row mean - full mean; the last column names the metrics outside full's seed range
    assert "| ABL_L1 | 1 | 0.300 | +0.090 | 0.0100 | +0.0000 | 1.100 | +0.000 | AbsRel |" in md
    assert "| ABL_RELU | 1 | 0.210 | +0.000 | 0.0100 | +0.0000 | 2.000 | +0.900 | RPE-R |" in md
    assert lines[-1].startswith("| PAPER | 1 | 0.400 | +0.190 |")  # the paper-faithful row closes the table
    # two seeds: flagged only when both lie outside on the same side, not when the mean does
    (tmp_path / "abl_relu" / "seed1.json").write_text(json.dumps(_record("abl_relu", 1, 0.17, 1.5)))
    (tmp_path / "abl_l1" / "seed1.json").write_text(json.dumps(_record("abl_l1", 1, 0.40, 1.1)))
    md = tables.render(tmp_path, EXP / "rows.toml").split("## Ablations")[1].split("## Orderings")[0]
    assert "| ABL_RELU | 2 | 0.190 ± 0.028 | -0.020 | 0.0100 ± 0.0000 | +0.0000 | 1.750 ± 0.354 | +0.650 | RPE-R |" in md
    assert "| ABL_L1 | 2 | 0.350 ± 0.071 | +0.140 | 0.0100 ± 0.0000 | +0.0000 | 1.100 ± 0.000 | +0.000 | AbsRel |" in md
    shutil.rmtree(tmp_path / "full")
    md = tables.render(tmp_path, EXP / "rows.toml")
    assert "(no records of `full` yet)" in md


def test_rpe_delta_of_zero_motion_is_the_motion_over_delta_frames():
    evaluate = _load("evaluate")
    n = 10
    k = np.arange(n)
    Q = make_pose(level_camera_rotation(0.02 * k), np.column_stack([0.1 * k, np.zeros(n), np.full(n, 1.5)]))
    zero = np.broadcast_to(np.eye(4), Q.shape).copy()
    for delta in (1, 3):
        rt, rr = evaluate.rpe_delta(zero, Q, delta)
        assert rt.shape == (n - delta,)
        assert np.allclose(rr, np.degrees(0.02 * delta)) and np.allclose(rt, np.linalg.norm(
            (np.linalg.inv(Q[:-delta]) @ Q[delta:])[:, :3, 3], axis=-1))
        rt, rr = evaluate.rpe_delta(Q, Q, delta)
        assert rt.max() < 1e-12 and rr.max() < 1e-6


def test_ship_requires_every_metric_to_beat_the_reference(tmp_path):
    ship = _load("ship")
    rec = _record("full", 0, 0.3, 1.0)  # depth 0.3/0.5 vs reference 0.9: errors better, deltas worse
    checks = {c["metric"]: c["passed"] for c in ship.record_checks(rec)}
    assert checks == {"abs_rel": True, "sq_rel": True, "rmse": True, "rmse_log": True, "delta1": False,
                      "delta2": False, "delta3": False, "rpe_t": True, "rpe_r": True}
    rec["test"]["depth"].update(delta1=0.95, delta2=0.97, delta3=0.99)
    rec["test"]["pose"]["consecutive"]["rpe_r"] = 2.25  # equal to zero motion is not better
    assert [c["metric"] for c in ship.record_checks(rec) if not c["passed"]] == ["rpe_r"]
    # a seed without its run directory is refused before anything is copied
    (tmp_path / "records" / "full").mkdir(parents=True)
    (tmp_path / "records" / "full" / "seed0.json").write_text(json.dumps(rec))
    before = (EXP.parent / "panosuncg" / "weights" / "full.safetensors").read_bytes()
    assert ship.main(["full", "--runs", str(tmp_path / "runs"), "--records", str(tmp_path / "records")]) == 2
    assert (EXP.parent / "panosuncg" / "weights" / "full.safetensors").read_bytes() == before


def test_reference_scores_are_cached_and_leave_no_submission_behind(tmp_path):
    """Two rows started together both score the reference: each writes its own temporary
    submission, so neither deletes the other's; the cache is reused by the second call."""
    from panosuncg.testing import write_room_dataset

    run = _load("run")
    data = write_room_dataset(tmp_path / "data", frames=4, height=16)
    runs = tmp_path / "runs"
    ref = run.reference_scores(data, runs)
    assert set(ref["depth"]) == set(DEPTH) and 0 < ref["depth"]["abs_rel"] < 1
    assert [p.name for p in runs.iterdir()] == ["reference.json"]
    (runs / "reference.json").write_text(json.dumps({**ref, "depth": {**ref["depth"], "abs_rel": 7.0}}))
    assert run.reference_scores(data, runs)["depth"]["abs_rel"] == 7.0  # read from the cache


def test_committed_tables_and_readme_block_are_the_generated_ones():
    """experiments/TABLES.md and README's results block are experiments/tables.py's output
    for the committed records: a number cannot be edited by hand or drift from its record."""
    tables = _load("tables")
    records = EXP / "records"
    assert (EXP / "TABLES.md").read_text(encoding="utf-8") == tables.render(records, EXP / "rows.toml"), \
        "run experiments/tables.py --out experiments/TABLES.md --readme README.md"
    readme = (EXP.parent / "README.md").read_text(encoding="utf-8")
    assert "<!-- experiments:table:readme:begin -->\n|" in readme
    assert tables.update_readme(readme, records, EXP / "rows.toml") == readme
