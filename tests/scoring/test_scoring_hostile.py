"""Hostile submissions (issue 24): no leak of the test set, bounded reads, one-line errors, strict outputs."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from panosuncg.errors import PanosuncgError
from panosuncg.scoring import leaderboard_markdown, score
from panosuncg.scoring.html import write_html
from panosuncg.scoring.problems import Problems
from panosuncg.scoring.report import Report
from panosuncg.scoring.submission import META_MAX_BYTES, DirSource
from panosuncg.testing import write_gt_dataset, write_submission

KEY = "scene_00001/traj_00"
H = 8


@pytest.fixture(scope="module")
def gt_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("gth") / "dataset"
    write_gt_dataset(root, splits={"train": 1, "test": 2}, trajectories=2, frames=3, height=H)
    return root


@pytest.fixture(scope="module")
def good(gt_root, tmp_path_factory) -> Path:
    return write_submission(gt_root, tmp_path_factory.mktemp("goodh") / "sub")


@pytest.fixture
def sub(good, tmp_path) -> Path:
    out = tmp_path / "sub"
    shutil.copytree(good, out)
    return out


def problems_of(path, gt_root) -> list[str]:
    with pytest.raises(PanosuncgError) as exc:
        score(path, gt_root)
    lines = str(exc.value).splitlines()
    assert re.fullmatch(r"submission rejected: \d+ problems?", lines[0]), lines
    return [x.strip() for x in lines[1:]]


def depth_file(sub: Path, i: int = 1, key: str = KEY, ext: str = "npy") -> Path:
    return sub / key / "depth" / f"{i:06d}.{ext}"


def multipart_exr(path: Path, first: np.ndarray, second: tuple[int, int]) -> None:
    """Part 0 = ``first`` (a correct frame), part 1 = zeros of size ``second``."""
    import OpenEXR

    h0, w0 = first.shape

    def part(a: np.ndarray, name: str):
        h, w = a.shape
        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
                  "dataWindow": ((0, 0), (w - 1, h - 1)), "displayWindow": ((0, 0), (w0 - 1, h0 - 1))}
        return OpenEXR.Part(header, {"Y": a}, name=name)

    OpenEXR.File([part(first, "depth"), part(np.zeros(second, np.float32), "bomb")]).write(str(path))


# ---------------------------------------------------------------- the test set does not leak


def _images(page: str) -> list[str]:
    return re.findall(r'<img src="([^"]+)"', page)


def test_default_html_shows_no_ground_truth(gt_root, good, tmp_path):
    """The default page's images depend on the submission only: the same submission scored
    against a dataset with other depth pixels gives the same images; no GT or error maps."""
    other = tmp_path / "other"
    write_gt_dataset(other, splits={"train": 1, "test": 2}, trajectories=2, frames=3, height=H, seed=7)
    pages = []
    for gt in (gt_root, other):
        report = score(good, gt)
        pages.append(write_html(report, tmp_path / "r.html", good, gt).read_text())
    assert _images(pages[0]) == _images(pages[1])
    assert len(_images(pages[0])) == 4  # frame 0 of each of the 4 test trajectories
    assert "ground truth" not in pages[0].lower() and "PRIVATE" not in pages[0]
    private = write_html(score(good, gt_root), tmp_path / "p.html", good, gt_root, private=True).read_text()
    assert "PRIVATE" in private and "ground truth" in private


def test_cli_html_private_is_explicit(gt_root, good, tmp_path, capsys):
    from panosuncg.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["score", str(good), "--gt", str(gt_root), "--out", str(tmp_path / "r.json"), "--html", str(tmp_path / "r.html")])
    assert exc.value.code == 0 and "PRIVATE" not in (tmp_path / "r.html").read_text()
    with pytest.raises(SystemExit) as exc:
        main(["score", str(good), "--gt", str(gt_root), "--out", str(tmp_path / "r.json"), "--html", str(tmp_path / "p.html"),
              "--html-private"])
    assert exc.value.code == 0 and "PRIVATE" in (tmp_path / "p.html").read_text()
    assert "do not publish" in capsys.readouterr().err


def test_hard_link_to_ground_truth_is_refused(gt_root, sub):
    depth_file(sub, 1).unlink()
    os.link(gt_root / KEY / "depth" / "000001.exr", depth_file(sub, 1, ext="exr"))
    (msg,) = problems_of(sub, gt_root)
    assert msg == f"{depth_file(sub, 1, ext='exr')}: has 2 hard links (a link could point at the ground truth); refused"


def test_files_are_opened_without_following_links_after_the_listing(gt_root, sub):
    """A link made after the submission was listed is refused when the file is opened."""
    problems = Problems()
    src = DirSource(sub, problems)
    assert not problems
    rel = f"{KEY}/depth/000001.npy"
    depth_file(sub, 1).unlink()
    os.link(depth_file(sub, 0), depth_file(sub, 1))
    with pytest.raises(PanosuncgError, match="hard links"):
        src.open(rel)
    depth_file(sub, 1).unlink()
    os.symlink(depth_file(sub, 0), depth_file(sub, 1))
    with pytest.raises(PanosuncgError, match="symbolic link"):
        src.open(rel)
    depth_dir = sub / KEY / "depth"
    depth_dir.rename(sub / KEY / "real")
    os.symlink(sub / KEY / "real", depth_dir)  # a folder swapped for a link
    with pytest.raises(PanosuncgError, match="symbolic link"):
        src.open(f"{KEY}/depth/000000.npy")


# ---------------------------------------------------------------- limits before reading


def test_multipart_and_multichannel_exr_are_refused_from_the_header(gt_root, sub):
    import OpenEXR

    g = np.load(depth_file(sub, 1))
    depth_file(sub, 1).unlink()
    multipart_exr(depth_file(sub, 1, ext="exr"), g, (64, 64))
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"Y": g, "Z": g}) as f:
        f.write(str(depth_file(sub, 2, ext="exr")))
    depth_file(sub, 2).unlink()
    msgs = problems_of(sub, gt_root)
    assert f"{depth_file(sub, 1, ext='exr')}: EXR has 2 parts, expected one (multi-part files are refused)" in msgs
    assert f"{depth_file(sub, 2, ext='exr')}: EXR has channels ['Y', 'Z'], expected one full-resolution 'Y'" in msgs


def test_caps_on_poses_meta_and_other_files(gt_root, good, tmp_path):
    z = tmp_path / "s.zip"
    with zipfile.ZipFile(z, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in sorted(good.rglob("*")):
            rel = f.relative_to(good).as_posix()
            if f.is_file() and rel != f"{KEY}/poses.txt":
                zf.write(f, rel)
        zf.writestr(f"{KEY}/poses.txt", b"#" * (8 << 20))  # 8 MiB of comment, 8 KiB compressed
        zf.writestr("notes.txt", b"x" * (2 << 20))
    msgs = problems_of(z, gt_root)
    assert f"{z}!{KEY}/poses.txt: larger than the limit of {(64 << 10) + 256 * 3} bytes for this file" in msgs
    assert f"{z}!notes.txt: {2 << 20} bytes, over the limit of {1 << 20} for a file that is not scored" in msgs
    big = tmp_path / "big"
    shutil.copytree(good, big)
    (big / "meta.json").write_text(json.dumps({"method": "m", "depth_scale": "relative", "notes": "x" * META_MAX_BYTES}))
    assert problems_of(big, gt_root) == [f"{big / 'meta.json'}: larger than the limit of {META_MAX_BYTES} bytes for this file"]


@pytest.mark.parametrize("text, why", [
    ('{"method": "m", "depth_scale": "relative", "x": ' + "[" * 30000 + "]" * 30000 + "}", "nested"),
    ('{"method": "m", "depth_scale": "relative", "x": ' + "9" * 5000 + "}", "invalid JSON"),
    ('{"method": "m", "depth_scale": "relative", "x": NaN}', "NaN is not a JSON number"),
    ('{"method": "two\\nlines", "depth_scale": "relative"}', "one line of printable characters"),
])
def test_hostile_meta_json_is_one_problem(gt_root, sub, text, why):
    (sub / "meta.json").write_text(text)
    (msg,) = problems_of(sub, gt_root)
    assert msg.startswith(f"{sub / 'meta.json'}: ") and why in msg


def test_huge_translations_are_one_problem(gt_root, sub):
    from panosuncg.geometry import read_tum, write_tum

    stamps, T = read_tum(sub / KEY / "poses.txt")
    T[:, :3, 3] = 1e308
    write_tum(sub / KEY / "poses.txt", stamps, T)
    (msg,) = problems_of(sub, gt_root)
    assert msg == f"{sub / KEY / 'poses.txt'}: pose 0 (0-based) is more than 1e+06 m from the origin"


def test_scoring_memory_is_bounded_whatever_is_sent(gt_root, good, tmp_path):
    """Peak memory while scoring hostile submissions stays within the stated bound
    (see docs/threat-model.md) above the interpreter's baseline: a 256 MiB second EXR part
    and a 63 MiB poses.txt are refused before they are decoded or read."""
    hostile = []
    exr = tmp_path / "exr"
    shutil.copytree(good, exr)
    g = np.load(depth_file(exr, 1))
    depth_file(exr, 1).unlink()
    multipart_exr(depth_file(exr, 1, ext="exr"), g, (8192, 8192))
    hostile.append(exr)
    z = tmp_path / "poses.zip"
    with zipfile.ZipFile(z, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in sorted(good.rglob("*")):
            rel = f.relative_to(good).as_posix()
            if f.is_file() and rel != f"{KEY}/poses.txt":
                zf.write(f, rel)
        zf.writestr(f"{KEY}/poses.txt", b"#" * (63 << 20))
    hostile.append(z)
    script = textwrap.dedent(f"""
        import sys
        from panosuncg.scoring import score
        from panosuncg.scoring.scoring import memory_bound
        from panosuncg.scoring.gt import load_ground_truth
        from panosuncg.dataset.build import peak_rss_mib
        from panosuncg.errors import PanosuncgError
        score({str(good)!r}, {str(gt_root)!r}, workers=2)  # warm: every library loaded
        base = peak_rss_mib()
        for path in {[str(p) for p in hostile]!r}:
            try:
                score(path, {str(gt_root)!r}, workers=2)
                sys.exit("accepted " + path)
            except PanosuncgError:
                pass
        print(base, peak_rss_mib(), memory_bound(load_ground_truth({str(gt_root)!r}), 2) / 2**20)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])})
    assert out.returncode == 0, out.stderr[-2000:]
    base, peak, bound = map(float, out.stdout.split())
    assert peak - base <= bound, (base, peak, bound)


# ---------------------------------------------------------------- strict outputs, one-line errors


def _report(method: str) -> Report:
    return Report(method=method, meta={"depth_scale": "relative"}, submission={},
                  dataset={"split": "test", "manifest_sha256": "0" * 64, "trajectories": 1, "frames": 1},
                  options={"align": "median", "min_depth": 1e-3, "max_depth": 10.0},
                  depth={"frames": 1, "frames_scored": 1, "metrics": {"abs_rel": 0.5, "rmse": float("nan")},
                         "scale_ratio": None, "per_scene": {}, "per_trajectory": {}})


def test_method_names_cannot_inject_markdown(tmp_path):
    evil = "x |\n# Owned | 0.000 |\n<script>alert(1)</script> [link](http://a)"
    md = _report(evil).to_markdown()
    assert not any(line.startswith(("# ", "<script")) for line in md.splitlines())
    assert "<script>" not in md and "](" not in md.replace("\\](", "")
    rows = [line for line in md.splitlines() if line.startswith("| x")]
    assert rows and all(len(re.findall(r"(?<!\\)\|", r)) == 9 for r in rows[:1])  # 8 columns: no forged cell
    board = leaderboard_markdown([_report(evil), _report("plain")])
    assert len(board.splitlines()) == 6 and "<script>" not in board
    page = write_html(_report(evil), tmp_path / "r.html").read_text()
    assert "<script>" not in page and "&lt;script&gt;" in page


def test_reports_are_strict_json(tmp_path):
    r = _report("m")
    r.to_json(tmp_path / "r.json")

    def refuse(name):
        raise ValueError(name)

    d = json.loads((tmp_path / "r.json").read_text(), parse_constant=refuse)
    assert d["depth"]["metrics"] == {"abs_rel": 0.5, "rmse": None}


def test_frame_names_are_ascii_full_matches_and_quoted(gt_root, sub):
    depth_file(sub, 0).rename(sub / KEY / "depth" / "\u0660\u0660\u0660\u0660\u0660\u0660.npy")  # Arabic-Indic zeros
    depth_file(sub, 1).rename(sub / KEY / "depth" / "000001.npy\n")
    (sub / KEY / "depth" / "x\nforged: line").write_bytes(b"")
    msgs = problems_of(sub, gt_root)
    assert any(m.startswith(f"{sub / KEY / 'depth'}/\u0660\u0660\u0660\u0660\u0660\u0660.npy: unexpected file") for m in msgs)
    assert any(m.startswith(f"{sub / KEY / 'depth'}/000001.npy\\n: unexpected file") for m in msgs)
    assert f"{sub / KEY / 'depth'}: missing 2 of 3 frames: 000000, 000001" in msgs
    assert not any(m.startswith("forged") for m in msgs)


def test_alignment_is_float64(gt_root, tmp_path):
    """Median scaling is scale-invariant down to float32's smallest values."""
    def scaled(c):
        return lambda g, key, i: (np.where(g > 0, g, 1) * np.float32(1.1) * np.float32(c)).astype(np.float32)

    one = score(write_submission(gt_root, tmp_path / "a", depth=scaled(1.0), with_poses=False), gt_root)
    tiny = score(write_submission(gt_root, tmp_path / "b", depth=scaled(1e-39), with_poses=False), gt_root)
    assert tiny.metric("abs_rel") == pytest.approx(one.metric("abs_rel"), rel=1e-4, abs=1e-6)


def test_out_below_a_file_is_one_line(gt_root, good, tmp_path, capsys):
    from panosuncg.cli import main

    (tmp_path / "f").write_text("")
    with pytest.raises(SystemExit) as exc:
        main(["score", str(good), "--gt", str(gt_root), "--out", str(tmp_path / "f" / "r.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 1 and err[-1].startswith(f"error: {tmp_path / 'f' / 'r.json'}: cannot write here")
