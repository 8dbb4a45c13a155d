"""Dataset builder: config validation, SPEC section 5 layout and manifest, determinism,
Dask equivalence, failure reporting, and resume after a kill."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from panosuncg.dataset import build as build_mod
from panosuncg.dataset.build import build
from panosuncg.dataset.config import config_from_dict, load_build_config
from panosuncg.dataset.manifest import KEYS, read_manifest
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_depth_exr, read_png, sha256_file

CONFIG = """
name = "t"
[scenes]
preset = "tiny"
count = 2
seed = 3
[splits]
train = 1
val = 0
test = 1
[trajectories]
count = 1
params = { frames = 4, min_frames = 2 }
[render]
height = 32
spp = 8
[compute]
chunk_frames = 2
retries = 1
"""


def write_config(tmp: Path, text: str = CONFIG) -> Path:
    p = tmp / "cfg.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted in-process build of CONFIG: (config path, dataset dir)."""
    tmp = tmp_path_factory.mktemp("ref")
    cfg_path = write_config(tmp)
    out = tmp / "ds"
    build(load_build_config(cfg_path), out, workers=0)
    return cfg_path, out


def manifest_bytes(ds: Path) -> bytes:
    return (ds / "dataset.json").read_bytes()


def test_config_errors_name_the_key(tmp_path):
    with pytest.raises(PanosuncgError, match=r"^render\.sppp: unknown key$"):
        config_from_dict({"scenes": {"count": 1}, "render": {"sppp": 4}})
    with pytest.raises(PanosuncgError, match="splits train"):
        config_from_dict({"scenes": {"count": 3}, "splits": {"train": 1, "test": 1}})
    with pytest.raises(PanosuncgError, match=r"^trajectories\.params\.speeed: unknown key$"):
        config_from_dict({"trajectories": {"params": {"speeed": 1.0}}})
    with pytest.raises(PanosuncgError, match=r"^scenes\.params\.layout\.roooms: unknown key$"):
        config_from_dict({"scenes": {"preset": "tiny", "params": {"layout": {"roooms": [1, 2]}}}})
    with pytest.raises(PanosuncgError, match="not found"):
        load_build_config(tmp_path / "missing.toml")
    bad = write_config(tmp_path, CONFIG.replace("height = 32", "height = 33"))
    with pytest.raises(PanosuncgError, match=rf"^{re.escape(str(bad))}: render\.height: "):
        load_build_config(bad)


def test_presets_load():
    tiny, paper = load_build_config("tiny"), load_build_config("panosuncg")
    assert tiny.scenes.count in (2, 3) and tiny.trajectories.count == 1 and tiny.render.height == 64
    assert (paper.scenes.count, paper.splits.train, paper.splits.test) == (103, 80, 23)
    assert paper.trajectories.count == 5 and paper.render.height == 512
    assert 20_000 <= 103 * 5 * paper.trajectory_config().frames <= 30_000
    small = load_build_config("small")
    assert set(small.splits_map()["train"]).isdisjoint(small.splits_map()["test"])


def test_layout_and_manifest(reference):
    _, ds = reference
    m = read_manifest(ds)
    assert set(KEYS) <= set(m) and m["schema"] == 1
    splits = m["splits"]
    assert splits["train"] == ["scene_00003"] and splits["test"] == ["scene_00004"]
    for name, ids in splits.items():
        assert (ds / "splits" / f"{name}.txt").read_text().split() == ids
    assert m["classes"][0] == {"id": 0, "name": "unknown"}
    files = m["files"]
    on_disk = {p.relative_to(ds).as_posix() for p in ds.rglob("*") if p.is_file()} - {"dataset.json"}
    assert set(files) == on_disk  # every file listed, nothing hidden or temporary left
    assert all(sha256_file(ds / rel) == h for rel, h in files.items())
    for sid in splits["train"] + splits["test"]:
        assert {"scene.json", "scene.glb"} <= {p.name for p in (ds / "scenes" / sid).iterdir()}
        for tid in m["scenes"][sid]["trajectories"]:
            info = m["trajectories"][f"{sid}/{tid}"]
            t = ds / sid / tid
            n = len([ln for ln in (t / "poses.txt").read_text().splitlines() if ln and not ln.startswith("#")])
            assert info == {"frames": n, "height": 32, "width": 64, "camera": "equirect"}
            for f in ("trajectory.json", "poses.txt", "poses_noisy.txt"):
                assert (t / f).is_file()
            for mod, ext in (("rgb", "png"), ("depth", "exr"), ("normal", "exr"), ("semantic", "png"), ("instance", "png")):
                assert sorted(p.name for p in (t / mod).iterdir()) == [f"{i:06d}.{ext}" for i in range(n)]
            depth = read_depth_exr(t / "depth/000000.exr")
            assert depth.shape == (32, 64) and depth.max() > 0.3 and depth.min() >= 0
            assert read_png(t / "semantic/000000.png").max() > 0


def test_dask_build_matches_serial_build(reference, tmp_path):
    """Two workers on an embedded LocalCluster give the same manifest as the in-process build."""
    cfg_path, ref = reference
    out = tmp_path / "dask"
    report = build(load_build_config(cfg_path), out, workers=2, memory_limit="3GiB")
    assert manifest_bytes(out) == manifest_bytes(ref)
    assert 1 <= len(report.peak_rss_mib) <= 2 and all(v > 0 for v in report.peak_rss_mib.values())  # per worker pid
    assert report.memory_limit_mib == 3072  # the limit reached the workers
    assert max(report.peak_rss_mib.values()) < report.memory_limit_mib


def test_memory_limit_is_checked_before_anything_is_written(reference, tmp_path):
    cfg = load_build_config(reference[0])
    for kwargs, match in [({"memory_limit": "lots"}, "not a size"), ({"memory_limit": "0"}, "not a size"),
                          ({"memory_limit": "2GiB", "workers": 0}, "LocalCluster only"),
                          ({"memory_limit": "2GiB", "scheduler": "tcp://127.0.0.1:1"}, "LocalCluster only")]:
        with pytest.raises(PanosuncgError, match=match):
            build(cfg, tmp_path / "out", **kwargs)
        assert not (tmp_path / "out").exists()


def test_existing_output_needs_resume_and_same_config(reference, tmp_path):
    cfg_path, ref = reference
    with pytest.raises(PanosuncgError, match="--resume"):
        build(load_build_config(cfg_path), ref, workers=0)
    other = load_build_config(write_config(tmp_path, CONFIG.replace("spp = 8", "spp = 4")))
    with pytest.raises(PanosuncgError, match=r"different config .*\(render\.spp: 8 -> 4\)"):
        build(other, ref, workers=0, resume=True)


def test_failed_task_is_retried_reported_and_resumable(reference, tmp_path, monkeypatch):
    """A task failing once is retried; one failing for good is reported after the rest of
    the work finished; a resume then completes the uninterrupted dataset."""
    cfg_path, ref = reference
    out = tmp_path / "ds"
    shutil.copytree(ref, out)
    for p in (out / "scene_00004/traj_00").glob("*/00000[1-3].*"):
        p.unlink()
    real = build_mod.task_frames
    calls = {"flaky": 0}

    def flaky_then_broken(out, sid, tid, start, stop, *rest):
        if sid == "scene_00003" and start == 0:
            calls["flaky"] += 1
            if calls["flaky"] == 1:
                raise RuntimeError("transient")
        if sid == "scene_00004" and start == 2:
            raise RuntimeError("broken chunk")
        return real(out, sid, tid, start, stop, *rest)

    monkeypatch.setattr(build_mod, "task_frames", flaky_then_broken)
    with pytest.raises(PanosuncgError, match=r"1 task\(s\) failed.*broken chunk.*--resume"):
        build(load_build_config(cfg_path), out, workers=0, resume=True)
    assert calls["flaky"] == 2
    assert manifest_bytes(out) == manifest_bytes(ref)  # a failed resume keeps the previous manifest
    assert (out / "scene_00004/traj_00/depth/000001.exr").exists()  # the other chunk finished
    assert not (out / "scene_00004/traj_00/depth/000002.exr").exists()
    monkeypatch.setattr(build_mod, "task_frames", real)
    build(load_build_config(cfg_path), out, workers=0, resume=True)
    assert manifest_bytes(out) == manifest_bytes(ref)


def test_resume_after_kill_gives_the_uninterrupted_manifest(reference, tmp_path):
    cfg_path, ref = reference
    out = tmp_path / "ds"
    env = {**os.environ, "PANOSUNCG_DEBUG": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "panosuncg", "build", str(cfg_path), "--out", str(out), "--workers", "0"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("scene_*/traj_*/rgb/*.png")):
            assert proc.poll() is None, "build ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (out / "dataset.json").exists()
    frames_before = len(list(out.glob("scene_*/traj_*/depth/*.exr")))
    assert frames_before < 8
    build(load_build_config(cfg_path), out, workers=0, resume=True)
    assert manifest_bytes(out) == manifest_bytes(ref)
    assert json.loads(manifest_bytes(out))["trajectories"]
