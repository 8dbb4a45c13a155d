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
    for name in ("baseline", "reference"):
        report = json.loads((out / f"report_{name}.json").read_text())
        assert report["depth"]["frames_scored"] > 0 and report["pose"]["pairs"] > 0
    assert (out / "preview.png").stat().st_size > 10_000
    assert (out / "REPORT.md").read_text().startswith("# panosuncg demo")
