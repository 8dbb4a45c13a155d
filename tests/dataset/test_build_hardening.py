"""Careless builds (issue 24): strict config types and ranges, resource estimate, lock,
verified resume, manifest pinning, and SIGINT / SIGTERM that stop a build cleanly."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import test_build
from test_build import manifest_bytes

from panosuncg.dataset import build as build_mod
from panosuncg.dataset.build import build, build_lock, estimate
from panosuncg.dataset.check import check_dataset
from panosuncg.dataset.config import config_from_dict, load_build_config
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import sha256_file

reference = test_build.reference  # the module's in-process build of test_build.CONFIG

TRAJ = "scene_00004/traj_00"


@pytest.mark.parametrize("data, key", [
    ({"render": {"height": "64"}}, "render.height"),
    ({"render": {"spp": 1e9}}, "render.spp"),
    ({"render": {"height": 100000}}, "render.height"),
    ({"render": {"modalities": []}}, "render.modalities"),
    ({"render": {"modalities": ["rgb", "rgb"]}}, "render.modalities"),
    ({"render": {"denoise": "yes"}}, "render.denoise"),
    ({"trajectories": {"noise_scale": float("inf")}}, "trajectories.noise_scale"),
    ({"trajectories": {"count": 10**6}}, "trajectories.count"),
    ({"trajectories": {"params": {"frames": 10**8}}}, "trajectories.params.frames"),
])
def test_config_types_and_ranges_are_strict(data, key):
    with pytest.raises(PanosuncgError, match=rf"^{re.escape(key)}: "):
        config_from_dict(data)


def test_binary_config_is_one_line(tmp_path):
    p = tmp_path / "cfg.toml"
    p.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(PanosuncgError, match="not UTF-8 text"):
        load_build_config(p)


def test_resources_are_estimated_and_refused_before_writing(tmp_path):
    cfg = config_from_dict({"render": {"height": 8192}, "trajectories": {"params": {"frames": 10}}})
    need = estimate(cfg)
    assert need["memory_per_process"] > 8192 * 16384 * 500
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert need["memory_per_process"] > total  # the machines this suite runs on have < 80 GiB
    with pytest.raises(PanosuncgError, match=r"8192-row render needs about \d+\.\d GiB per process"):
        build(cfg, tmp_path / "out", workers=0)
    assert not (tmp_path / "out").exists()
    many = config_from_dict({"scenes": {"count": 100000}, "splits": {"train": 100000}, "render": {"height": 2048},
                             "trajectories": {"count": 1000, "params": {"frames": 1000}}})
    with pytest.raises(PanosuncgError, match=r"100000000000 frames need about .* of disk"):
        build(many, tmp_path / "out", workers=0)
    assert not (tmp_path / "out").exists()


def test_a_second_build_or_resume_into_a_locked_folder_is_refused(reference, tmp_path):
    cfg_path, _ = reference
    out = tmp_path / "ds"
    with build_lock(out):
        for resume in (False, True):
            with pytest.raises(PanosuncgError, match="another build"):
                build(load_build_config(cfg_path), out, workers=0, resume=resume)
    assert not any(out.iterdir())  # the lock leaves no file behind


def test_resume_re_renders_altered_files_and_keeps_the_manifest_on_failure(reference, tmp_path, monkeypatch):
    cfg_path, ref = reference
    out = tmp_path / "ds"
    shutil.copytree(ref, out)
    depth = out / TRAJ / "depth" / "000001.exr"
    depth.write_bytes(ref.joinpath(TRAJ, "depth", "000002.exr").read_bytes())  # a laundered ground-truth file
    poses = out / TRAJ / "poses.txt"
    poses.write_text(poses.read_text().replace("0.", "1.", 1))

    def broken(*args):
        raise RuntimeError("no renders today")

    monkeypatch.setattr(build_mod, "task_frames", broken)
    with pytest.raises(PanosuncgError, match="failed"):
        build(load_build_config(cfg_path), out, workers=0, resume=True)
    assert manifest_bytes(out) == manifest_bytes(ref)  # kept: a failed resume loses nothing
    monkeypatch.undo()
    report = build(load_build_config(cfg_path), out, workers=0, resume=True)
    assert manifest_bytes(out) == manifest_bytes(ref)
    assert sha256_file(depth) == sha256_file(ref / TRAJ / "depth" / "000001.exr")
    assert check_dataset(out, samples=0).ok
    assert f"{TRAJ}/poses.txt" in report.remade or f"{TRAJ}/depth/000001.exr" in report.remade


def test_check_expect_pins_the_manifest(reference, tmp_path):
    _, ref = reference
    digest = sha256_file(ref / "dataset.json")
    assert check_dataset(ref, samples=0, expect=digest).ok
    out = tmp_path / "ds"
    shutil.copytree(ref, out)
    f = out / TRAJ / "depth" / "000001.exr"
    f.write_bytes(f.with_name("000002.exr").read_bytes())  # another valid frame's depth
    text = (out / "dataset.json").read_text()
    (out / "dataset.json").write_text(text.replace(sha256_file(ref / TRAJ / "depth" / "000001.exr"), sha256_file(f)))
    assert check_dataset(out, samples=0).ok  # an edited manifest vouches for the edited file ...
    pinned = check_dataset(out, samples=0, expect=digest)
    assert not pinned.ok and "is not the expected" in pinned.problems[0].message  # ... unless it is pinned


def _start(cfg_path: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "panosuncg", "build", str(cfg_path), "--out", str(out), *extra],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])})


def _interrupt(proc: subprocess.Popen, sig: int, ready) -> float:
    """Wait until ``ready()``, send ``sig``; returns how long the build took to exit."""
    try:
        deadline = time.monotonic() + 120
        while not ready():
            assert proc.poll() is None, f"build ended before it could be stopped: {proc.stderr.read()}"
            assert time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(sig)
        t0 = time.monotonic()
        proc.wait(timeout=60)
        return time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_signals_stop_the_build_with_and_without_workers_and_resume_finishes_it(reference, tmp_path):
    """SIGINT stops an in-process build, SIGTERM a resumed one on a LocalCluster, each within
    seconds and leaving only complete files; a frame altered in between (known from the
    task journal, there is no dataset.json yet) is rendered again by the final resume."""
    cfg_path, ref = reference
    out = tmp_path / "ds"

    def depth_frames() -> int:
        return len(list(out.glob("scene_*/traj_*/depth/0*.exr")))

    proc = _start(cfg_path, out, "--workers", "0")
    stopped = _interrupt(proc, signal.SIGINT, lambda: depth_frames() >= 1)
    assert proc.returncode == 130 and stopped < 10, (proc.returncode, stopped, proc.stderr.read())
    first = depth_frames()
    assert not (out / "dataset.json").exists() and first < 8
    assert not list(out.rglob(".*.tmp*"))  # only complete files under their names

    proc = _start(cfg_path, out, "--resume", "--workers", "1", "--threads", "1")
    stopped = _interrupt(proc, signal.SIGTERM, lambda: depth_frames() > first)
    assert proc.returncode == 130 and stopped < 20, (proc.returncode, stopped, proc.stderr.read())
    assert not (out / "dataset.json").exists() and depth_frames() < 8
    assert not list(out.rglob(".*.tmp*"))

    done = sorted(out.glob("scene_*/traj_*/depth/0*.exr"))[0]
    good = done.read_bytes()
    done.write_bytes(sorted(ref.glob("scene_*/traj_*/depth/0*.exr"))[-1].read_bytes())  # altered, still valid
    report = build(load_build_config(cfg_path), out, workers=0, resume=True)
    assert done.relative_to(out).as_posix() in report.remade
    assert done.read_bytes() == good and manifest_bytes(out) == manifest_bytes(ref)


def test_cli_one_line_errors_and_expect(reference, tmp_path, capsys):
    from panosuncg.cli import main

    cfg_path, ref = reference
    (tmp_path / "file").write_text("")
    with pytest.raises(SystemExit) as exc:
        main(["build", str(cfg_path), "--out", str(tmp_path / "file" / "ds"), "--workers", "0"])
    assert exc.value.code == 1
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith(f"error: {tmp_path / 'file' / 'ds'}: cannot use")
    with pytest.raises(SystemExit) as exc:
        main(["check", str(ref), "--samples", "0", "--expect", "0" * 64])
    assert exc.value.code == 1 and "is not the expected" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["check", str(ref), "--samples", "0", "--expect", sha256_file(ref / "dataset.json")])
    assert exc.value.code == 0
