"""Packaging: presets ship inside the package, and a wheel installed outside the checkout builds."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from panosuncg.scenes import load_config, load_preset, preset_names

ROOT = Path(__file__).resolve().parents[1]
PACKAGED = ROOT / "panosuncg" / "presets" / "scenes"
EXAMPLES = ROOT / "scenes"


def test_top_level_scene_examples_load_and_match_the_packaged_presets():
    examples = sorted(p.stem for p in EXAMPLES.glob("*.toml"))
    assert examples and examples == preset_names()
    for name in examples:
        # Byte for byte: re-sync with `cp scenes/*.toml panosuncg/presets/scenes/`.
        assert (EXAMPLES / f"{name}.toml").read_bytes() == (PACKAGED / f"{name}.toml").read_bytes(), name
        assert load_config(EXAMPLES / f"{name}.toml") == load_preset(name)


def test_wheel_installed_outside_the_checkout_builds_tiny(tmp_path):
    # Build from a copy: setuptools leaves build/ (with stale modules) next to the sources.
    src = tmp_path / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / f, src / f)
    shutil.copytree(ROOT / "panosuncg", src / "panosuncg", ignore=shutil.ignore_patterns("__pycache__"))
    pip = [sys.executable, "-m", "pip", "-q", "--disable-pip-version-check"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", tmp_path / "dist", src],
                   check=True, cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("panosuncg-*.whl")
    site = tmp_path / "site"
    subprocess.run([*pip, "install", "--no-deps", "--target", site, wheel], check=True, cwd=tmp_path)

    env = {**os.environ, "PYTHONPATH": str(site)}  # before the venv's editable finder
    run = tmp_path / "run"
    run.mkdir()
    code = ("import sys, panosuncg; print(panosuncg.__file__); from panosuncg.cli import main; "
            "sys.argv = ['panosuncg', 'build', 'tiny', '--out', 'ds', '--workers', '0']; main()")
    res = subprocess.run([sys.executable, "-c", code], cwd=run, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    assert Path(res.stdout.splitlines()[0]).is_relative_to(site)
    manifest = json.loads((run / "ds" / "dataset.json").read_text())
    assert manifest["config"]["name"] == "tiny" and len(manifest["scenes"]) == 3
