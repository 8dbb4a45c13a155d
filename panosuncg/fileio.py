"""Atomic file writing and the image formats of SPEC section 5.

Every writer goes through :func:`atomic_path`: data is written to a hidden temporary
name in the target directory and renamed into place, so a file under its final name
is always complete.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it to ``path`` on success.

    The temporary keeps the final suffix so libraries that dispatch on it still work.
    On an exception the temporary is removed and ``path`` is untouched.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    except OSError as exc:  # a parent is a file, no permission, read-only file system, ...
        raise PanosuncgError(f"cannot write here ({exc.strerror or exc})", path) from None
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; published files follow the umask
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text(path: str | os.PathLike, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def json_text(obj) -> str:
    """``obj`` as indented, key-sorted, strict JSON (stable bytes for hashing; NaN and
    infinities are refused with ValueError: they are not JSON)."""
    return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike, obj) -> None:
    """Write ``obj`` as :func:`json_text`, atomically."""
    write_text(path, json_text(obj))


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def read_json(path: str | os.PathLike) -> dict:
    """Parse a strict JSON file (no NaN / Infinity); PanosuncgError naming it if unusable."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"), parse_constant=_no_constant)
    except FileNotFoundError:
        raise PanosuncgError("file not found", path) from None
    except IsADirectoryError:
        raise PanosuncgError("is a directory, expected a JSON file", path) from None
    except RecursionError:
        raise PanosuncgError("invalid JSON (nested too deeply)", path) from None
    except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError, NaN, a 5000-digit integer
        raise PanosuncgError(f"invalid JSON ({str(exc).splitlines()[0]})", path) from None


def sha256_file(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def write_exr(path: str | os.PathLike, channels: dict[str, np.ndarray]) -> None:
    """Write float32 channels to a ZIP-compressed scanline EXR, atomically.

    ``channels`` maps a name to [H, W], or "RGB" / "RGBA" to [H, W, 3 / 4] (stored as
    channels R, G, B[, A] without copying them apart first).
    Example: ``write_exr(p, {"Y": depth})`` or ``write_exr(p, {"RGB": normal})``.
    """
    import OpenEXR

    chans = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in channels.items()}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        with OpenEXR.File(header, chans) as f:
            f.write(str(tmp))


def read_exr(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read an EXR into ``{channel name: float32 [H, W]}``; raises PanosuncgError if unreadable."""
    import OpenEXR

    try:
        with OpenEXR.File(str(path), separate_channels=True) as f:
            return {k: np.asarray(c.pixels, dtype=np.float32) for k, c in f.channels().items()}
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError/OSError
        raise PanosuncgError(f"unreadable EXR ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})", path) from None


def write_depth_exr(path: str | os.PathLike, depth: np.ndarray) -> None:
    """Range depth [H, W] float32 metres -> single-channel "Y" EXR (SPEC section 5)."""
    write_exr(path, {"Y": depth})


def read_depth_exr(path: str | os.PathLike) -> np.ndarray:
    ch = read_exr(path)
    if "Y" not in ch:
        raise PanosuncgError(f"depth EXR has no 'Y' channel (has {sorted(ch)})", path)
    return ch["Y"]


def write_normal_exr(path: str | os.PathLike, normal: np.ndarray) -> None:
    """Camera-frame unit normals [H, W, 3] -> EXR channels R, G, B."""
    write_exr(path, {"RGB": normal})


def read_normal_exr(path: str | os.PathLike) -> np.ndarray:
    ch = read_exr(path)
    try:
        return np.stack([ch["R"], ch["G"], ch["B"]], axis=-1)
    except KeyError:
        raise PanosuncgError(f"normal EXR needs R, G, B channels (has {sorted(ch)})", path) from None


def write_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write uint8 [H, W] / [H, W, 3] or uint16 [H, W] as PNG, atomically.

    Encoded by libpng (imagecodecs) at zlib level 1 with one fixed row filter and zlib's
    run-length strategy: Pillow, which tries all five filters on every row, is slower at a
    slightly larger size (``bench/bench_write.py``; ``docs/design/rendering.md``, "Writing
    the files").
    """
    import imagecodecs

    if image.dtype == np.uint16:
        if image.ndim != 2:
            raise ValueError("uint16 PNGs must be single channel [H, W]")
    elif image.dtype != np.uint8:
        raise ValueError(f"PNG needs uint8 or uint16, got {image.dtype}")
    # Label images are flat regions (UP compresses them best), colour rows are smooth (SUB);
    # after either filter, run-length matching alone is as small as full LZ77 and faster.
    flt = imagecodecs.PNG.FILTER.UP if image.dtype == np.uint16 else imagecodecs.PNG.FILTER.SUB
    write_bytes(path, imagecodecs.png_encode(np.ascontiguousarray(image), level=1, filter=flt,
                                             strategy=imagecodecs.PNG.STRATEGY.RLE))


def read_png(path: str | os.PathLike) -> np.ndarray:
    """Read a PNG as uint8 [H, W, C] / [H, W] or uint16 [H, W] (16-bit label images)."""
    from PIL import Image

    try:
        with Image.open(path) as img:
            img.load()
            if img.mode in ("I;16", "I;16B", "I"):
                return np.asarray(img, dtype=np.uint16)
            return np.asarray(img)
    except FileNotFoundError:
        raise PanosuncgError("file not found", path) from None
    except Exception as exc:  # noqa: BLE001 - PIL raises many types
        raise PanosuncgError(f"unreadable PNG ({exc})", path) from None


def linear_to_srgb8(rgb: np.ndarray) -> np.ndarray:
    """Linear float RGB [..., 3] -> 8-bit sRGB (IEC 61966-2-1 curve), clipped."""
    x = np.clip(rgb, 0.0, 1.0)
    s = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(s * 255.0).astype(np.uint8)


def _srgb8_table() -> np.ndarray:
    s = [i / 255.0 for i in range(256)]
    return np.array([v / 12.92 if v <= 0.04045 else math.pow((v + 0.055) / 1.055, 2.4) for v in s], np.float32)


_SRGB8_LINEAR = _srgb8_table()


def srgb8_to_linear(img: np.ndarray) -> np.ndarray:
    """8-bit sRGB [..., 3] (uint8) -> linear float32 in [0, 1].

    A table made in float64 by Python's ``math``: numpy's float32 ``power`` takes SIMD
    kernels that differ in the last bits between AVX2 and AVX-512 machines, which made
    generated scenes (their light levels) differ between them."""
    img = np.asarray(img)
    if img.dtype != np.uint8:
        raise TypeError(f"srgb8_to_linear takes uint8 sRGB, got {img.dtype}")
    return _SRGB8_LINEAR[img]
