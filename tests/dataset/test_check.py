"""`panosuncg check`: passes a correct tiny dataset, fails each corrupted variant naming the problem."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from panosuncg.cli import cli
from panosuncg.dataset.check import check_dataset
from panosuncg.fileio import read_png, write_depth_exr
from panosuncg.geometry import read_tum, write_tum
from panosuncg.testing import copy_dataset, rehash

TRAJ = "scene_00000/traj_01"


@pytest.fixture
def copy(tiny_dataset, tmp_path):
    return copy_dataset(tiny_dataset, tmp_path / "ds")


def _problems(report) -> list[str]:
    return [str(p) for p in report.problems]


def test_clean_dataset_passes_with_summary_preview_and_json(tiny_dataset, tmp_path):
    preview, js = tmp_path / "preview.png", tmp_path / "report.json"
    result = CliRunner().invoke(cli, ["check", str(tiny_dataset), "--preview", str(preview), "--json", str(js)])
    assert result.exit_code == 0, result.output
    assert "passed every check" in result.output
    report = json.loads(js.read_text())
    assert report["ok"] and report["problems"] == []
    s = report["summary"]
    assert s["frames"] == 24 and s["trajectories"] == 4 and s["scenes"] == {"train": 1, "val": 1, "test": 1}
    assert 0.5 < s["depth_m"]["min"] < s["depth_m"]["mean"] < s["depth_m"]["max"] < 8
    assert set(s["class_frequency"]) <= {"unknown", "wall", "floor", "ceiling", "light", "box"}
    assert abs(sum(s["class_frequency"].values()) - 1) < 1e-9 and s["class_frequency"]["wall"] > 0.1
    # the ground truth explains the images far better than a perturbed pose
    assert s["geometry"]["pairs"] == 20 and s["geometry"]["ratio_max"] < 0.6
    assert s["geometry"]["consistent_min"] > 0.9
    assert all(t["ok"] and len(t["pairs"]) == 5 for t in report["trajectories"])
    img = read_png(preview)
    assert img.ndim == 3 and img.shape[0] > 4 * 128 and img.std() > 10


def test_flipped_pose_fails_the_geometric_check(copy):
    ts, T = read_tum(copy / TRAJ / "poses.txt")
    T[3, :3, :3] = T[3, :3, :3] @ np.diag([-1.0, 1.0, -1.0])  # the camera turned around
    write_tum(copy / TRAJ / "poses.txt", ts, T)
    rehash(copy)  # hashes agree: only the geometry can tell
    report = check_dataset(copy, samples=8)
    assert [p.path for p in report.problems] == [TRAJ]
    assert "geometric check failed for 2 of 5 frame pairs" in report.problems[0].message
    bad = next(t for t in report.trajectories if t.key == TRAJ)
    assert {p.target for p in bad.failed} == {2, 3}
    assert all(t.ratio_max < 0.6 for t in report.trajectories if t.key != TRAJ)


def test_swapped_frames_fail_the_geometric_check(copy):
    for mod, ext in (("rgb", "png"), ("depth", "exr"), ("normal", "exr"), ("semantic", "png"), ("instance", "png")):
        a, b = copy / TRAJ / mod / f"000002.{ext}", copy / TRAJ / mod / f"000003.{ext}"
        data = a.read_bytes()
        a.write_bytes(b.read_bytes())
        b.write_bytes(data)
    rehash(copy)
    report = check_dataset(copy)
    assert _problems(report) and all(p.path == TRAJ for p in report.problems)
    bad = next(t for t in report.trajectories if t.key == TRAJ)
    assert {p.target for p in bad.failed} == {1, 2, 3}
    assert all(p.ratio > 0.7 for p in bad.failed)


def test_truncated_exr_and_changed_byte_are_named(copy):
    exr = copy / TRAJ / "depth/000001.exr"
    exr.write_bytes(exr.read_bytes()[: exr.stat().st_size // 2])
    png = copy / "scene_00001/traj_00/rgb/000004.png"
    data = bytearray(png.read_bytes())
    data[len(data) // 2] ^= 0x01
    png.write_bytes(bytes(data))
    report = check_dataset(copy)
    probs = _problems(report)
    assert f"{TRAJ}/depth/000001.exr: sha256 differs from dataset.json (file changed or truncated)" in probs
    assert any(p.startswith(f"{TRAJ}/depth/000001.exr: unreadable EXR") for p in probs)
    assert "scene_00001/traj_00/rgb/000004.png: sha256 differs from dataset.json (file changed or truncated)" in probs
    assert {p.path for p in report.problems} <= {f"{TRAJ}/depth/000001.exr", "scene_00001/traj_00/rgb/000004.png"}


def test_scene_in_two_splits(copy):
    (copy / "splits/train.txt").write_text("scene_00000\nscene_00001\n")
    m = json.loads((copy / "dataset.json").read_text())
    m["splits"]["train"].append("scene_00001")
    (copy / "dataset.json").write_text(json.dumps(m))
    rehash(copy)
    probs = _problems(check_dataset(copy, samples=0))
    assert probs == ["splits: scene scene_00001 is in more than one split: train and val"]


def test_cli_exits_1_naming_each_problem(copy):
    (copy / "stray.txt").write_text("left behind")
    (copy / "scene_00002/traj_00/semantic/000005.png").unlink()
    lines = (copy / "scene_00001/traj_00/poses_noisy.txt").read_text().splitlines()
    (copy / "scene_00001/traj_00/poses_noisy.txt").write_text("\n".join(lines[:-1]) + "\n")
    result = CliRunner().invoke(cli, ["check", str(copy), "--samples", "2"])
    assert result.exit_code == 1
    out = result.output
    assert "stray.txt: not listed in dataset.json" in out
    assert "scene_00002/traj_00/semantic/000005.png: listed in dataset.json but missing" in out
    assert "scene_00002/traj_00/semantic/000005.png: missing (trajectory has 6 frames)" in out
    assert "scene_00001/traj_00/poses_noisy.txt: 5 poses but dataset.json lists 6 frames" in out
    assert "scene_00001/traj_00/poses_noisy.txt: sha256 differs" in out


def test_wrong_dtype_shape_and_values(copy):
    d = np.ones((64, 128), np.float32)
    d[0, 0] = np.nan
    write_depth_exr(copy / TRAJ / "depth/000000.exr", d)
    import OpenEXR

    half = {"Y": np.ones((64, 128), np.float16)}
    with OpenEXR.File({"type": OpenEXR.scanlineimage}, half) as f:
        f.write(str(copy / TRAJ / "depth/000004.exr"))
    (copy / TRAJ / "semantic/000002.png").write_bytes((copy / TRAJ / "rgb/000002.png").read_bytes())
    m = json.loads((copy / "dataset.json").read_text())
    m["classes"] = [c for c in m["classes"] if c["name"] != "box"]
    (copy / "dataset.json").write_text(json.dumps(m))
    rehash(copy)
    probs = _problems(check_dataset(copy, samples=0))
    assert f"{TRAJ}/depth/000000.exr: depth has NaN, inf or negative values" in probs
    assert f"{TRAJ}/depth/000004.exr: expected float32 (64, 128), got ['float16'] [(64, 128)]" in probs
    assert f"{TRAJ}/semantic/000002.png: expected uint16 (64, 128), got uint8 (64, 128, 3)" in probs
    assert any(p.startswith(f"{TRAJ}/semantic/000001.png: class ids [24] are not in the class table") for p in probs)


def test_broken_manifest_and_missing_directory(copy, tmp_path):
    (copy / "dataset.json").write_text("{not json")
    report = check_dataset(copy)
    assert len(report.problems) == 1 and report.problems[0].path == "dataset.json"
    assert "invalid JSON" in report.problems[0].message
    result = CliRunner().invoke(cli, ["check", str(tmp_path / "nowhere")])
    assert result.exit_code != 0


def test_cubemap_dataset(tmp_path):
    """Cubemap strips (the renderer's w x 6w layout) pass; a flipped pose still fails."""
    from panosuncg.dataset import PanoSequenceDataset
    from panosuncg.errors import PanosuncgError
    from panosuncg.testing import write_tiny_dataset

    root = write_tiny_dataset(tmp_path / "cube", height=64, frames=3, camera="cubemap")
    report = check_dataset(root)
    assert report.ok, _problems(report)
    assert report.summary["resolutions"] == ["cubemap 32x192"] and report.summary["geometry"]["pairs"] == 8
    ts, T = read_tum(root / TRAJ / "poses.txt")
    T[1, :3, :3] = T[1, :3, :3] @ np.diag([-1.0, 1.0, -1.0])
    write_tum(root / TRAJ / "poses.txt", ts, T)
    rehash(root)
    assert [p.path for p in check_dataset(root).problems] == [TRAJ]
    with pytest.raises(PanosuncgError, match="reads equirect datasets"):
        PanoSequenceDataset(root, "train")


def test_geometric_check_skips_coarse_frames(tiny_dataset):
    report = check_dataset(tiny_dataset, min_height=128)
    assert report.ok and report.summary["geometry"]["pairs"] == 0
    assert all(t.skipped and "64 < 128" in t.skipped for t in report.trajectories)
