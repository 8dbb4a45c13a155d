"""Foundation: CLI surface, Mitsuba variant choice, atomic file I/O and image formats."""

import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from panosuncg import _mitsuba, fileio
from panosuncg.cli import cli
from panosuncg.errors import PanosuncgError

SPEC_COMMANDS = ["demo", "scene", "trajectory", "render", "build", "train", "predict", "score", "check", "preview"]


def test_cli_help_lists_spec_commands():
    result = CliRunner().invoke(cli, ["--help"])
    assert result.exit_code == 0
    for name in SPEC_COMMANDS:
        assert name in cli.commands, name
        sub = CliRunner().invoke(cli, [name, "--help"])
        assert sub.exit_code == 0, (name, sub.output)


def test_cli_version_and_one_line_errors(tmp_path):
    out = subprocess.run([sys.executable, "-m", "panosuncg", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and "panosuncg" in out.stdout
    bad = subprocess.run([sys.executable, "-m", "panosuncg", "check", str(tmp_path / "missing")], capture_output=True, text=True)
    assert bad.returncode != 0
    assert "Traceback" not in bad.stderr
    assert len(bad.stderr.strip().splitlines()) <= 3


def test_find_libllvm_prefers_newest_supported(tmp_path, monkeypatch):
    for name in ["libLLVM-15.so.1", "libLLVM-17.so.1", "libLLVM-19.so"]:
        (tmp_path / name).write_bytes(b"")
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    monkeypatch.setattr(_mitsuba, "_LLVM_GLOBS", (str(tmp_path / "libLLVM-*.so*"),))
    assert _mitsuba.find_libllvm() == str(tmp_path / "libLLVM-19.so")
    (tmp_path / "libLLVM-19.so").unlink()
    (tmp_path / "libLLVM-17.so.1").unlink()
    assert _mitsuba.find_libllvm() is None  # LLVM 15 crashes Dr.Jit 1.5: never picked
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", str(tmp_path / "libLLVM-15.so.1"))
    assert _mitsuba.find_libllvm() == str(tmp_path / "libLLVM-15.so.1")  # the user's choice wins


def test_mitsuba_variant_is_usable():
    mi = _mitsuba.mitsuba()
    assert mi.variant() in ("llvm_ad_rgb", "cuda_ad_rgb")
    scene = mi.load_dict({"type": "scene", "s": {"type": "sphere"}})
    assert scene.bbox().valid()


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "a" / "frame.exr"
    with pytest.raises(RuntimeError):
        with fileio.atomic_path(target) as tmp:
            tmp.write_bytes(b"partial")
            raise RuntimeError("killed")
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def test_image_round_trips(tmp_path):
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.1, 9.0, (8, 16)).astype(np.float32)
    fileio.write_depth_exr(tmp_path / "d.exr", depth)
    assert np.array_equal(fileio.read_depth_exr(tmp_path / "d.exr"), depth)
    normal = rng.normal(size=(8, 16, 3)).astype(np.float32)
    fileio.write_normal_exr(tmp_path / "n.exr", normal)
    assert np.array_equal(fileio.read_normal_exr(tmp_path / "n.exr"), normal)
    labels = rng.integers(0, 60000, (8, 16)).astype(np.uint16)
    fileio.write_png(tmp_path / "s.png", labels)
    back = fileio.read_png(tmp_path / "s.png")
    assert back.dtype == np.uint16 and np.array_equal(back, labels)
    rgb = rng.integers(0, 256, (8, 16, 3)).astype(np.uint8)
    fileio.write_png(tmp_path / "c.png", rgb)
    assert np.array_equal(fileio.read_png(tmp_path / "c.png"), rgb)
    lin = fileio.srgb8_to_linear(rgb)
    assert np.array_equal(fileio.linear_to_srgb8(lin), rgb)
    # the table is the float64 curve rounded once to float32, whatever numpy's SIMD kernels
    s = np.arange(256) / 255.0
    exact = np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)
    np.testing.assert_array_equal(fileio.srgb8_to_linear(np.arange(256, dtype=np.uint8)), exact.astype(np.float32))
    with pytest.raises(TypeError, match="uint8"):
        fileio.srgb8_to_linear(lin)


def test_truncated_exr_is_one_clear_error(tmp_path):
    p = tmp_path / "d.exr"
    fileio.write_depth_exr(p, np.ones((16, 32), np.float32))
    p.write_bytes(p.read_bytes()[:100])
    with pytest.raises(PanosuncgError, match="unreadable EXR"):
        fileio.read_depth_exr(p)


def test_atomic_write_gives_normal_permissions(tmp_path):
    import os

    fileio.write_text(tmp_path / "x.txt", "hi")
    mode = os.stat(tmp_path / "x.txt").st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask
