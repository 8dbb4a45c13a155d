"""Benchmark harness: every validation case is rejected with a message naming the file."""

from __future__ import annotations

import json
import os
import shutil
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest

from panosuncg.errors import PanosuncgError
from panosuncg.scoring import score
from panosuncg.testing import write_gt_dataset, write_submission

KEY = "scene_00001/traj_00"  # test split of the fixture: scene_00001, scene_00002 (train: scene_00000)
H, W = 8, 16


@pytest.fixture(scope="module")
def gt_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("gtv") / "dataset"
    write_gt_dataset(root, splits={"train": 1, "test": 2}, trajectories=2, frames=3, height=H)
    return root


@pytest.fixture(scope="module")
def good(gt_root, tmp_path_factory) -> Path:
    return write_submission(gt_root, tmp_path_factory.mktemp("good") / "sub")


@pytest.fixture
def sub(good, tmp_path) -> Path:
    out = tmp_path / "sub"
    shutil.copytree(good, out)
    return out


def rejected(path, gt_root, *, count: int | None = None) -> list[str]:
    with pytest.raises(PanosuncgError) as exc:
        score(path, gt_root)
    lines = str(exc.value).splitlines()
    assert lines[0].startswith("submission rejected: ")
    if count is not None:
        assert lines[0] == f"submission rejected: {count} problem{'s' if count > 1 else ''}", lines
    return [x.strip() for x in lines[1:]]


def frame(sub: Path, i: int = 1, key: str = KEY) -> Path:
    return sub / key / "depth" / f"{i:06d}.npy"


def test_valid_submission_passes(good, gt_root):
    assert score(good, gt_root).depth["frames"] == 12


def test_missing_frame(sub, gt_root):
    frame(sub, 1).unlink()
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg == f"{sub / KEY / 'depth'}: missing 1 of 3 frames: 000001"


def test_extra_frame(sub, gt_root):
    shutil.copy(frame(sub, 0), frame(sub, 3))
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg.startswith(f"{sub / KEY / 'depth'}: 1 extra frame(s) beyond the trajectory's 3") and msg.endswith("000003.npy")


def test_frame_given_twice(sub, gt_root):
    from panosuncg.fileio import write_depth_exr

    write_depth_exr(frame(sub, 1).with_suffix(".exr"), np.load(frame(sub, 1)))
    (msg,) = rejected(sub, gt_root, count=1)
    assert "frame 000001 given twice" in msg


def test_unknown_scene_other_split_and_unknown_trajectory(sub, gt_root):
    shutil.copytree(sub / KEY, sub / "scene_00099" / "traj_00")
    shutil.copytree(sub / KEY, sub / "scene_00000" / "traj_00")
    shutil.copytree(sub / KEY, sub / "scene_00001" / "traj_07")
    msgs = rejected(sub, gt_root, count=3)
    assert any(m.startswith(f"{sub / 'scene_00099'}: unknown scene") for m in msgs)
    assert any(m.startswith(f"{sub / 'scene_00000'}: scene of the 'train' split, not 'test'") for m in msgs)
    assert f"{sub / 'scene_00001' / 'traj_07'}: unknown trajectory (scene scene_00001 has traj_00, traj_01)" in msgs


def test_unexpected_file(sub, gt_root):
    (sub / KEY / "depth" / "frame1.npy").write_bytes(b"x")
    (sub / "README.md").write_text("notes")  # top-level notes are allowed and listed as ignored
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg.startswith(f"{sub / KEY / 'depth' / 'frame1.npy'}: unexpected file")


@pytest.mark.parametrize(
    ("array", "message"),
    [
        (np.ones((H, W + 1), np.float32), f"shape ({H}, {W + 1}), expected ({H}, {W}) or (6, {H // 2}, {H // 2}) cubemap"),
        (np.ones((6, H // 2 + 1, H // 2 + 1), np.float32), "shape (6, 5, 5), expected"),
        (np.ones((H, W), np.float64), "dtype float64, expected float32 (convert with .astype(numpy.float32))"),
        (np.ones((H, W), np.float16), "dtype float16, expected float32"),
        (np.ones((H, W), np.int32), "dtype int32, expected float32"),
    ],
)
def test_wrong_shape_or_dtype(sub, gt_root, array, message):
    np.save(frame(sub), array)
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg.startswith(f"{frame(sub)}: ") and message in msg


@pytest.mark.parametrize(
    ("value", "message"),
    [(np.nan, "1 NaN depth value(s)"), (np.inf, "1 inf depth value(s)"), (-np.inf, "1 inf, 1 zero or negative"),
     (0.0, "1 zero or negative depth value(s)"), (-2.0, "1 zero or negative depth value(s)")],
)
def test_bad_values(sub, gt_root, value, message):
    a = np.load(frame(sub))
    a[2, 3] = value
    np.save(frame(sub), a)
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg.startswith(f"{frame(sub)}: {message}") and "finite and > 0" in msg


def test_bad_values_in_invalid_gt_pixels_are_still_rejected(sub, gt_root):
    from panosuncg.scoring.gt import load_ground_truth

    g = load_ground_truth(gt_root).read_depth(KEY, 1)
    a = np.load(frame(sub))
    a[g == 0] = np.nan  # where the ground truth has no depth
    a[0, 0] = np.nan  # in the beyond-max-depth patch of the synthetic ground truth
    np.save(frame(sub), a)
    (msg,) = rejected(sub, gt_root, count=1)
    assert "NaN" in msg


def test_pickle_is_refused(sub, gt_root):
    np.save(frame(sub), np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg == f"{frame(sub)}: holds Python objects, which would need pickle; refused"


def test_unreadable_and_truncated_npy(sub, gt_root):
    frame(sub, 0).write_bytes(b"this is not an npy file at all")
    data = frame(sub, 1).read_bytes()
    frame(sub, 1).write_bytes(data[:-10])
    frame(sub, 2).write_bytes(data + b"junk")
    msgs = rejected(sub, gt_root, count=3)
    assert msgs[0].startswith(f"{frame(sub, 0)}: not a valid .npy file")
    assert msgs[1] == f"{frame(sub, 1)}: truncated .npy ({len(data) - 10} bytes, its header needs {len(data)})"
    assert msgs[2] == f"{frame(sub, 2)}: .npy has 4 trailing bytes after the array"


def test_unreadable_truncated_and_half_exr(sub, gt_root, tmp_path):
    import OpenEXR

    from panosuncg.fileio import write_depth_exr

    exr = [frame(sub, i).with_suffix(".exr") for i in range(3)]
    for i, p in enumerate(exr):
        write_depth_exr(p, np.load(frame(sub, i)))
        frame(sub, i).unlink()
    data = exr[0].read_bytes()
    exr[0].write_bytes(b"\x76\x2f\x31\x01 not really")
    exr[1].write_bytes(data[: len(data) - 40])
    with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, {"Y": np.ones((H, W), np.float16)}) as f:
        f.write(str(exr[2]))
    msgs = rejected(sub, gt_root, count=3)
    assert msgs[0].startswith(f"{exr[0]}: unreadable EXR")
    assert msgs[1].startswith(f"{exr[1]}: unreadable or truncated EXR")
    assert msgs[2] == f"{exr[2]}: dtype float16, expected float32 (convert with .astype(numpy.float32))"


def test_malformed_poses(sub, gt_root):
    p = sub / KEY / "poses.txt"
    lines = p.read_text().splitlines()
    p.write_text("\n".join(lines[:-1] + ["0.3 1 2 3 0 0 0"]) + "\n")
    q = sub / "scene_00001" / "traj_01" / "poses.txt"
    q.write_text("\n".join(q.read_text().splitlines()[:-1]) + "\n")  # one pose short
    r = sub / "scene_00002" / "traj_00" / "poses.txt"
    rows = r.read_text().splitlines()
    r.write_text("\n".join(rows[:-2] + [rows[-1], rows[-2]]) + "\n")  # last two swapped
    (sub / "scene_00002" / "traj_01" / "poses.txt").unlink()
    msgs = rejected(sub, gt_root, count=4)
    assert msgs[0].startswith(f"{p}: line {len(lines)}: expected 8 numbers")
    assert msgs[1] == f"{q}: 2 poses, the trajectory has 3 frames (one pose per frame, in frame order)"
    assert msgs[2].startswith(f"{r}: timestamp of pose 2 is not after pose 1")
    assert msgs[3] == f"{sub / 'scene_00002' / 'traj_01' / 'poses.txt'}: missing (the submission has poses for other trajectories)"


@pytest.mark.parametrize(
    ("meta", "message"),
    [(None, "missing"), ("{nope", "invalid JSON"), ({"method": "x"}, "depth_scale: Field required"),
     ({"method": "x", "depth_scale": "metres"}, "depth_scale: Input should be 'relative' or 'metric'"),
     ({"method": "", "depth_scale": "metric"}, "method: String should have at least 1 character")],
)
def test_bad_meta(sub, gt_root, meta, message):
    path = sub / "meta.json"
    if meta is None:
        path.unlink()
    else:
        path.write_text(meta if isinstance(meta, str) else json.dumps(meta))
    (msg,) = rejected(sub, gt_root, count=1)
    assert msg.startswith(f"{path}: ") and message in msg


def test_meta_extra_keys_are_kept(sub, gt_root):
    (sub / "meta.json").write_text(json.dumps({"method": "m", "depth_scale": "metric", "paper": "arXiv:1"}))
    assert score(sub, gt_root).meta["paper"] == "arXiv:1"


def test_empty_submission(tmp_path, gt_root):
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "meta.json").write_text(json.dumps({"method": "m", "depth_scale": "metric"}))
    (msg,) = rejected(tmp_path / "e", gt_root, count=1)
    assert "neither depth maps" in msg


def test_all_problems_are_reported_not_only_the_first(sub, gt_root):
    frame(sub, 0).unlink()
    np.save(frame(sub, 1, "scene_00002/traj_01"), np.ones((3, 3), np.float32))
    (sub / "scene_00002" / "traj_00" / "poses.txt").write_text("garbage\n")
    msgs = rejected(sub, gt_root, count=3)
    assert [m.split(": ")[0] for m in msgs] == [
        str(sub / KEY / "depth"), str(frame(sub, 1, "scene_00002/traj_01")), str(sub / "scene_00002" / "traj_00" / "poses.txt")
    ]


def test_problem_list_is_capped(sub, gt_root):
    for key in ("scene_00001/traj_00", "scene_00001/traj_01", "scene_00002/traj_00"):
        for i in range(3):
            np.save(frame(sub, i, key), np.ones((2, 2), np.float32))
    with pytest.raises(PanosuncgError) as exc:
        score(sub, gt_root, max_problems=4)
    lines = str(exc.value).splitlines()
    assert lines[0] == "submission rejected: 9 problems" and len(lines) == 6
    assert lines[-1].strip() == "... and 5 more (only the first 4 are listed)"


def test_symlink_in_directory_submission(sub, gt_root, tmp_path):
    outside = tmp_path / "outside.npy"
    shutil.copy(frame(sub), outside)
    frame(sub).unlink()
    os.symlink(outside, frame(sub))
    msgs = rejected(sub, gt_root)
    assert f"{frame(sub)}: is a symbolic link (links could point outside the submission)" in msgs


# ---------------------------------------------------------------- zip archives


def make_zip(src: Path, path: Path, extra=()) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in sorted(src.rglob("*")):
            if f.is_file():
                zf.write(f, f.relative_to(src).as_posix())
        for info, data in extra:
            zf.writestr(info, data)
    return path


def link_entry(name: str, target: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info


def test_zip_slip_is_refused_and_writes_nothing(good, gt_root, tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    escape = tmp_path / "escaped.npy"
    npy = frame(good, 1).read_bytes()
    z = make_zip(good, work / "evil.zip", extra=[
        ("../escaped.npy", npy),
        (f"{KEY}/depth/../../../../escaped.npy", npy),
        (str(escape), npy),  # absolute
        ("C:/windows.npy", npy),
        (link_entry(f"{KEY}/link.npy", "/etc/passwd"), "/etc/passwd"),
    ])
    before = sorted(p for p in tmp_path.rglob("*"))
    monkeypatch.chdir(work)
    msgs = rejected(z, gt_root, count=5)
    assert sorted(p for p in tmp_path.rglob("*")) == before and not escape.exists()
    assert f"{z}!../escaped.npy: path with '..' in archive (would escape the submission)" in msgs
    assert f"{z}!{KEY}/depth/../../../../escaped.npy: path with '..' in archive (would escape the submission)" in msgs
    assert f"{z}!{escape}: absolute path in archive" in msgs
    assert f"{z}!C:/windows.npy: absolute path in archive" in msgs
    assert f"{z}!{KEY}/link.npy: symbolic link in archive" in msgs


def test_zip_size_and_entry_limits(good, gt_root, tmp_path, monkeypatch):
    from panosuncg.scoring import scoring

    z = make_zip(good, tmp_path / "big.zip", extra=[("notes.txt", b"\0" * (1 << 20))])
    monkeypatch.setattr(scoring, "size_limits", lambda gt: (1 << 20, 10))
    msgs = rejected(z, gt_root, count=2)
    assert any(m.startswith(f"{z}: archive has ") and m.endswith("entries, over the limit of 10") for m in msgs)
    assert any(m.startswith(f"{z}: archive expands to ") and m.endswith(f"bytes, over the limit of {1 << 20}") for m in msgs)


def test_zip_problems_name_the_entry(good, gt_root, tmp_path):
    z = tmp_path / "s.zip"
    with zipfile.ZipFile(z, "w") as zf:
        for f in sorted(good.rglob("*")):
            if f.is_file() and f != frame(good, 1):
                zf.write(f, f.relative_to(good).as_posix())
        zf.writestr(f"{KEY}/depth/000001.npy", frame(good, 1).read_bytes()[:-8])
    (msg,) = rejected(z, gt_root, count=1)
    assert msg.startswith(f"{z}!{KEY}/depth/000001.npy: truncated .npy")


def test_corrupt_zip_member_and_not_a_zip(good, gt_root, tmp_path):
    z = make_zip(good, tmp_path / "c.zip")
    data = bytearray(z.read_bytes())
    with zipfile.ZipFile(z) as zf:
        info = zf.getinfo(f"{KEY}/depth/000002.npy")
    off = info.header_offset + 30 + len(info.filename) + 40
    data[off : off + 8] = b"\xff" * 8  # damage the compressed stream
    z.write_bytes(bytes(data))
    msgs = rejected(z, gt_root)
    assert any(m.startswith(f"{z}!{KEY}/depth/000002.npy: ") for m in msgs)
    (tmp_path / "n.zip").write_bytes(b"PK not really")
    with pytest.raises(PanosuncgError, match="not a readable zip archive"):
        score(tmp_path / "n.zip", gt_root)


def test_ground_truth_problems_are_clear(good, tmp_path):
    with pytest.raises(PanosuncgError, match="ground-truth dataset directory not found"):
        score(good, tmp_path / "nope")
    (tmp_path / "gt").mkdir()
    (tmp_path / "gt" / "dataset.json").write_text(json.dumps({"splits": {"test": ["scene_00001"]}}))
    with pytest.raises(PanosuncgError, match="unknown split 'val'"):
        score(good, tmp_path / "gt", split="val")


def test_manifest_without_trajectories_falls_back_to_listing(good, gt_root, tmp_path):
    gt = tmp_path / "gt"
    shutil.copytree(gt_root, gt)
    m = json.loads((gt / "dataset.json").read_text())
    del m["trajectories"]
    (gt / "dataset.json").write_text(json.dumps(m))
    a, b = score(good, gt_root), score(good, gt)
    assert a.depth["metrics"] == b.depth["metrics"] and b.dataset["frames"] == 12
