"""The scoring-only install: scoring a submission needs no Mitsuba, torch, Dask or TensorBoard.

The base install (``pip install panosuncg``, alias ``panosuncg[scoring]``) holds numpy,
scipy, OpenEXR, pillow, matplotlib, pydantic, click and tqdm; the rest is ``[full]``. Here
the heavy packages are made unimportable in a fresh interpreter, as if not installed.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "mitsuba", "drjit", "dask", "distributed", "tensorboard", "trimesh", "evo")

PRELUDE = f"""
import sys
class Missing:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {HEAVY!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}")
sys.meta_path.insert(0, Missing())
from pathlib import Path
from panosuncg.testing import write_submission, write_gt_dataset
from panosuncg.cli import main
def run(argv):
    try:
        main(argv)
    except SystemExit as exc:
        return exc.code
"""


def _python(code: str, tmp_path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", PRELUDE + code], cwd=tmp_path, capture_output=True, text=True)


def test_score_a_submission_without_the_heavy_packages(tmp_path):
    code = f"""
write_gt_dataset("gt", frames=3, height=16)
sub = write_submission("gt", "sub", depth=lambda g, key, i: 1.1 * g + 0.5)
assert run(["score", str(sub), "--gt", "gt", "--out", "r.json", "--html", "r.html"]) == 0
import json
r = json.loads(Path("r.json").read_text())
assert 0 < r["depth"]["metrics"]["abs_rel"] < 1, r["depth"]["metrics"]
assert Path("r.html").stat().st_size > 0
print(sorted(m for m in sys.modules if m.split(".")[0] in {HEAVY!r}))
"""
    res = _python(code, tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_cube_depth_without_torch_is_one_clear_error(tmp_path):
    code = """
import numpy as np
write_gt_dataset("gt", frames=2, height=16)
sub = write_submission("gt", "sub", depth=lambda g, key, i: np.ones((6, 8, 8), np.float32))
print("rc", run(["score", str(sub), "--gt", "gt", "--out", "r.json"]))
"""
    res = _python(code, tmp_path)
    assert res.stdout.strip().splitlines()[-1] == "rc 1", res.stderr[-3000:]
    # The harness lists every rejected file, one line each, after its progress bar.
    problems = [ln for ln in res.stderr.splitlines() if "cube-layout depth needs torch" in ln]
    assert len(problems) == 8 and all("/depth/00000" in ln and ".npy" in ln for ln in problems)
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "r.json").exists()


def test_extras_split_the_toolkit_from_scoring():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    base = {d.split(">")[0].split("[")[0].split("<")[0] for d in project["dependencies"]}
    extras = project["optional-dependencies"]
    assert not base & {*HEAVY, "pyoidn", "safetensors"}
    full = {d.split(">")[0].split("[")[0].split("<")[0] for d in extras["full"]}
    assert {"torch", "mitsuba", "dask", "tensorboard"} <= full and "evo" not in full
    assert any(d.startswith("evo") for d in extras["dev"])
    assert ".[full,dev]" in (ROOT / "scripts" / "bootstrap.sh").read_text()
