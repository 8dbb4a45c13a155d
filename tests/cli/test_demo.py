"""`panosuncg demo` end to end on the embedded tiny preset, as a newcomer runs it."""

import json
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_demo_runs_the_whole_pipeline(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.run([sys.executable, "-m", "panosuncg", "demo", "--out", str(out)], capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Leaderboard" in proc.stdout and "constant depth, zero motion" in proc.stdout
    manifest = json.loads((out / "dataset" / "dataset.json").read_text())
    assert manifest["splits"]["test"]
    reports = {name: json.loads((out / f"report_{name}.json").read_text()) for name in ("baseline", "reference")}
    for report in reports.values():
        assert report["depth"]["frames_scored"] > 0 and report["pose"]["pairs"] > 0
    # the shipped weights learned depth: better than a constant map on every Table 1 metric
    ours, const = (reports[n]["depth"]["metrics"] for n in ("baseline", "reference"))
    for name in ("abs_rel", "sq_rel", "rmse", "rmse_log"):
        assert ours[name] < 0.9 * const[name], name
    for name in ("delta1", "delta2", "delta3"):
        assert ours[name] > const[name], name
    assert ours["delta1"] > const["delta1"] + 0.1
    # ...and camera motion: better than "no motion" in translation and in rotation
    pose, still = (reports[n]["pose"]["metrics"] for n in ("baseline", "reference"))
    assert pose["rpe_t"] < 0.5 * still["rpe_t"]
    assert pose["rpe_r"] < still["rpe_r"]
    assert (out / "preview.png").stat().st_size > 10_000
    assert (out / "REPORT.md").read_text().startswith("# panosuncg demo")
