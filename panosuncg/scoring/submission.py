"""Reading a submission safely: a directory or a ``.zip`` of one (SPEC section 6).

Nothing is ever extracted: zip members are read straight from the archive after
every entry name has been checked (no absolute paths, no ``..``, no links, no
encryption, no duplicates, bounded entry count and expanded size). Directory
submissions may not contain symbolic links or hard-linked files: each file is
opened component by component with ``O_NOFOLLOW``, refused when its link count is
over one, and read from the descriptor that was checked. Every read is capped
(:data:`META_MAX_BYTES`, :func:`panosuncg.scoring.validate.poses_max_bytes`,
:data:`OTHER_MAX_BYTES`, and a frame's expected size), so nothing a submitter sends
is read into memory beyond what a valid submission needs. ``.npy`` files are parsed
header first (never with pickle) and EXRs header first (one part, flat, ``Y`` only,
the expected size) so shape, dtype and truncation are known before any pixel is
decoded.
"""

from __future__ import annotations

import errno
import io
import os
import re
import stat
import threading
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from panosuncg.errors import PanosuncgError
from panosuncg.scoring.problems import Problems

META = "meta.json"
META_MAX_BYTES = 64 << 10
"""Largest accepted ``meta.json`` (it is copied into the report)."""
META_MAX_DEPTH = 8
"""Deepest accepted nesting of objects and lists in ``meta.json``."""
OTHER_MAX_BYTES = 1 << 20
"""Largest accepted file that is neither a frame, ``poses.txt`` nor ``meta.json`` (never read)."""
METHOD_MAX_CHARS = 200
_DRIVE_RE = re.compile(r"^[A-Za-z]:")
_O_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_O_FLAGS = os.O_RDONLY | getattr(os, "O_CLOEXEC", 0) | _O_NOFOLLOW


def printable(s: str) -> str:
    """``s`` with every non-printable character (newline, control, bidi, ...) escaped, so a
    file name cannot forge lines or hide text in an error message."""
    if s.isprintable():
        return s
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in s)


class Meta(BaseModel):
    """``meta.json``: extra keys (paper, url, notes, ...) are kept as given."""

    model_config = ConfigDict(extra="allow")

    method: str = Field(min_length=1, max_length=METHOD_MAX_CHARS)
    depth_scale: Literal["relative", "metric"]

    @field_validator("method")
    @classmethod
    def _one_line(cls, v: str) -> str:
        if not v.isprintable():
            raise ValueError("must be one line of printable characters")
        return v


class Source:
    """Read-only view of a submission's regular files, by ``/``-separated relative path."""

    kind: str
    label: str
    files: dict[str, int]  # relative path -> size in bytes

    def display(self, rel: str) -> str:
        raise NotImplementedError

    def open(self, rel: str) -> BinaryIO:
        raise NotImplementedError

    def read_bytes(self, rel: str, limit: int) -> bytes:
        """The file's bytes; PanosuncgError naming it when it holds more than ``limit``."""
        try:
            with self.open(rel) as f:
                data = f.read(limit + 1)
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
            raise PanosuncgError(f"unreadable ({_first_line(exc)})", self.display(rel)) from None
        if len(data) > limit:
            raise PanosuncgError(f"larger than the limit of {limit} bytes for this file", self.display(rel))
        return data

    def close(self) -> None:
        pass

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class DirSource(Source):
    kind = "dir"

    def __init__(self, root: Path, problems: Problems):
        self.root = root
        self.label = str(root)
        self.files = {}
        for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
            here = Path(dirpath)
            for name in sorted(dirnames + filenames):
                p = here / name
                rel = p.relative_to(root).as_posix()
                st = os.lstat(p)
                if stat.S_ISLNK(st.st_mode):
                    problems.add(self.display(rel), "is a symbolic link (links could point outside the submission)")
                elif stat.S_ISREG(st.st_mode) and st.st_nlink > 1:
                    problems.add(self.display(rel), _HARD_LINK.format(st.st_nlink))
                elif stat.S_ISREG(st.st_mode):
                    self.files[rel] = st.st_size
                elif not stat.S_ISDIR(st.st_mode):
                    problems.add(self.display(rel), "is not a regular file")
            dirnames[:] = [d for d in dirnames if not os.path.islink(here / d)]

    def display(self, rel: str) -> str:
        return str(self.root / rel)

    def open(self, rel: str) -> BinaryIO:
        """Open ``rel`` without following a link at any level; refuse anything but a regular
        file with one link. The returned file is the one that was checked."""
        fd = -1
        try:
            fd = os.open(self.root, _O_FLAGS | getattr(os, "O_DIRECTORY", 0))
            for part in rel.split("/")[:-1]:
                sub = os.open(part, _O_FLAGS | getattr(os, "O_DIRECTORY", 0), dir_fd=fd)
                os.close(fd)
                fd = sub
            leaf = os.open(rel.rsplit("/", 1)[-1], _O_FLAGS | getattr(os, "O_NONBLOCK", 0), dir_fd=fd)
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.ENOTDIR):
                raise PanosuncgError("is or lies below a symbolic link (links could point outside the submission)",
                                     self.display(rel)) from None
            raise PanosuncgError(f"unreadable ({exc.strerror})", self.display(rel)) from None
        finally:
            if fd >= 0:
                os.close(fd)
        st = os.fstat(leaf)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink > 1:
            os.close(leaf)
            why = _HARD_LINK.format(st.st_nlink) if stat.S_ISREG(st.st_mode) else "is not a regular file"
            raise PanosuncgError(why, self.display(rel))
        return os.fdopen(leaf, "rb")


_HARD_LINK = "has {} hard links (a link could point at the ground truth); refused"


def check_zip_entry(info: zipfile.ZipInfo) -> str | None:
    """The reason a zip entry is refused, or None if its name and type are safe."""
    name = info.filename
    parts = re.split(r"[\\/]", name.rstrip("/"))
    if name.startswith(("/", "\\")) or _DRIVE_RE.match(name):
        return "absolute path in archive"
    if ".." in parts:
        return "path with '..' in archive (would escape the submission)"
    if any(p in ("", ".") for p in parts) or "\\" in name or "\x00" in name:
        return "malformed path in archive"
    if stat.S_ISLNK(info.external_attr >> 16):
        return "symbolic link in archive"
    if info.flag_bits & 0x1:
        return "encrypted archive entry"
    return None


class ZipSource(Source):
    kind = "zip"

    def __init__(self, path: Path, problems: Problems, max_bytes: int, max_entries: int):
        self.label = str(path)
        _check_zip_directory(path, max_bytes, max_entries)
        try:
            self.zf = zipfile.ZipFile(path)
            infos = self.zf.infolist()
        except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError) as exc:
            raise PanosuncgError(f"not a readable zip archive ({exc})", path) from None
        self.files = {}
        self._names: dict[str, str] = {}
        if len(infos) > max_entries:
            problems.add(self.label, f"archive has {len(infos)} entries, over the limit of {max_entries}")
        total = sum(i.file_size for i in infos)
        if total > max_bytes:
            problems.add(self.label, f"archive expands to {total} bytes, over the limit of {max_bytes}")
        seen = set()
        for info in infos:
            reason = check_zip_entry(info)
            if reason:
                problems.add(f"{self.label}!{info.filename}", reason)
                continue
            if info.filename in seen:
                problems.add(f"{self.label}!{info.filename}", "duplicate entry in archive")
            seen.add(info.filename)
            if not info.is_dir():
                self.files[info.filename] = info.file_size
        self.prefix = _common_prefix(self.files)
        if self.prefix:
            self.files = {k[len(self.prefix):]: v for k, v in self.files.items()}

    def display(self, rel: str) -> str:
        return f"{self.label}!{self.prefix}{rel}"

    def open(self, rel: str) -> BinaryIO:
        try:
            return self.zf.open(self.prefix + rel)
        except (KeyError, zipfile.BadZipFile, NotImplementedError, RuntimeError) as exc:
            raise PanosuncgError(f"unreadable archive entry ({exc})", self.display(rel)) from None

    def close(self) -> None:
        self.zf.close()


def _check_zip_directory(path: Path, max_bytes: int, max_entries: int) -> None:
    """Refuse an archive whose file or central directory is far too large before ``zipfile``
    parses it (it keeps one object per entry in memory); the exact limits are checked on
    the parsed entries."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            end = zipfile._EndRecData(f)  # the end-of-central-directory record, as zipfile reads it
    except OSError as exc:
        raise PanosuncgError(f"unreadable ({exc.strerror})", path) from None
    if size > max_bytes:
        raise PanosuncgError(f"archive is {size} bytes, over the limit of {max_bytes}", path)
    if end is None:
        raise PanosuncgError("not a readable zip archive (no end of central directory)", path)
    entries, cd_size = end[zipfile._ECD_ENTRIES_TOTAL], end[zipfile._ECD_SIZE]
    if entries > 4 * max_entries or cd_size > max_entries * 1024 + (1 << 20):  # the exact counts are checked after
        raise PanosuncgError(f"archive directory lists {entries} entries in {cd_size} bytes, over the limit of "
                             f"{max_entries} entries", path)


def _common_prefix(files: dict[str, int]) -> str:
    """``"NAME/"`` when the archive holds one top folder with ``meta.json`` in it, else ``""``."""
    if META in files:
        return ""
    tops = {k.split("/", 1)[0] for k in files}
    if len(tops) == 1 and "/" in next(iter(files), ""):
        top = tops.pop()
        if f"{top}/{META}" in files:
            return f"{top}/"
    return ""


def open_submission(path: str | os.PathLike, *, max_bytes: int, max_entries: int) -> Source:
    """Open a submission directory or ``.zip``, checking every entry before use.

    Raises:
        PanosuncgError listing every unsafe entry (absolute, ``..``, link, encrypted,
        duplicate) and a too large or too crowded archive; nothing is extracted.
    """
    path = Path(path)
    problems = Problems()
    if path.is_dir():
        src: Source = DirSource(path, problems)
    elif path.is_file():
        src = ZipSource(path, problems, max_bytes, max_entries)
    else:
        raise PanosuncgError("submission not found", path)
    if problems:
        src.close()
    problems.raise_if_any()
    return src


def read_meta(src: Source, problems: Problems) -> Meta | None:
    """Parse and check ``meta.json``; appends a problem and returns None if it is unusable."""
    import json

    if META not in src.files:
        problems.add(src.display(META), "missing (needs {\"method\": str, \"depth_scale\": \"relative\"|\"metric\"})")
        return None
    try:
        data = json.loads(src.read_bytes(META, META_MAX_BYTES).decode("utf-8"), parse_constant=_no_constant)
        if (depth := _nesting(data)) > META_MAX_DEPTH:
            raise ValueError(f"nested {depth} levels deep, over the limit of {META_MAX_DEPTH}")
        return Meta.model_validate(data)
    except PanosuncgError as exc:
        problems.add(exc.path or src.display(META), exc.message)
    except ValidationError as exc:
        for e in exc.errors():
            loc = ".".join(str(x) for x in e["loc"]) or "(top level)"
            problems.add(src.display(META), f"{loc}: {e['msg']}")
    except RecursionError:
        problems.add(src.display(META), f"invalid JSON (nested too deeply; the limit is {META_MAX_DEPTH})")
    except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError, a 5000-digit integer, NaN
        problems.add(src.display(META), f"invalid JSON ({_first_line(exc)})")
    return None


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _nesting(x) -> int:
    """Depth of nested lists/objects in parsed JSON (0 for a scalar), without recursion."""
    deepest, stack = 0, [(x, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict | list):
            deepest = max(deepest, d)
            if d <= META_MAX_DEPTH:
                stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest


# ---------------------------------------------------------------- arrays


@dataclass(frozen=True)
class ArrayHeader:
    """Shape and dtype of a depth file, known before its pixels are read."""

    shape: tuple[int, ...]
    dtype: np.dtype


# numpy parses a .npy header with ast.literal_eval, and CPython 3.11's parser is not
# thread-safe (concurrent parses raised "SystemError: AST constructor recursion depth
# mismatch" in the test suite); submissions are validated and scored on threads.
_NPY_PARSE = threading.Lock()


def npy_header(f: BinaryIO, size: int) -> ArrayHeader:
    """Parse a ``.npy`` header and check the file size against it.

    Raises:
        PanosuncgError (without a path) for a bad magic string, an unsupported
        version, an object dtype (would need pickle), or a size that disagrees with
        the header (truncated or trailing bytes).
    """
    fmt = np.lib.format
    try:
        version = fmt.read_magic(f)
        if version not in ((1, 0), (2, 0)):
            raise PanosuncgError(f"unsupported .npy format version {version[0]}.{version[1]}")
        with _NPY_PARSE:
            read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape, _, dtype = read(f)
    except (ValueError, EOFError, SyntaxError) as exc:
        raise PanosuncgError(f"not a valid .npy file ({str(exc).splitlines()[0]})") from None
    if dtype.hasobject:
        raise PanosuncgError("holds Python objects, which would need pickle; refused")
    expected = f.tell() + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    if size < expected:
        raise PanosuncgError(f"truncated .npy ({size} bytes, its header needs {expected})")
    if size > expected:
        raise PanosuncgError(f".npy has {size - expected} trailing bytes after the array")
    return ArrayHeader(tuple(int(s) for s in shape), dtype)


def frame_max_bytes(height: int, width: int) -> int:
    """Largest accepted depth file for a ground truth of [height, width]: the raw float32
    pixels twice over (an incompressible EXR's overhead) plus 1 MiB of header."""
    return 2 * height * width * 4 + (1 << 20)


def exr_header(f: BinaryIO) -> ArrayHeader:
    """Size of an EXR's data window as an [H, W] header, from the header alone.

    Raises:
        PanosuncgError (without a path) unless the file has exactly one part, flat
        (scanline, or tiled with one level: no deep data, no mip/rip maps), holding
        exactly one full-resolution channel "Y". Its pixel type is checked on reading.
    """
    import OpenEXR

    try:
        with OpenEXR.File(f, header_only=True) as exr:  # the header's channel list lives only while open
            parts = len(exr.parts)
            h = exr.header(0) if parts else {}
            kind = h.get("type", OpenEXR.scanlineimage)
            levels = h["tiles"].mode if kind == OpenEXR.tiledimage else OpenEXR.ONE_LEVEL
            chans = [(c.name, c.xSampling, c.ySampling) for c in h.get("channels", [])]
            lo, hi = h.get("dataWindow", ((0, 0), (-1, -1)))
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError
        raise PanosuncgError(f"unreadable EXR ({_first_line(exc)})") from None
    if parts != 1:
        raise PanosuncgError(f"EXR has {parts} parts, expected one (multi-part files are refused)")
    if kind not in (OpenEXR.scanlineimage, OpenEXR.tiledimage):
        raise PanosuncgError(f"EXR is a {getattr(kind, 'name', kind)} image, expected a flat scanline or tiled one")
    if levels != OpenEXR.ONE_LEVEL:
        raise PanosuncgError("tiled EXR with mip or rip map levels, expected one level")
    names = sorted(printable(c[0]) for c in chans)
    if "Y" not in names:
        raise PanosuncgError(f"EXR has no 'Y' channel (has {names[:8]})")
    if len(chans) != 1 or chans[0][1:] != (1, 1):
        raise PanosuncgError(f"EXR has channels {names[:8]}, expected one full-resolution 'Y'")
    return ArrayHeader((int(hi[1]) - int(lo[1]) + 1, int(hi[0]) - int(lo[0]) + 1), np.dtype(np.float32))


def read_header(src: Source, rel: str) -> ArrayHeader:
    """Header of the depth file ``rel`` (``.npy`` or ``.exr``); errors name the file."""
    try:
        with src.open(rel) as f:
            if rel.endswith(".npy"):
                return npy_header(f, src.files[rel])
            return exr_header(f)
    except PanosuncgError as exc:
        raise PanosuncgError(exc.message, exc.path or src.display(rel)) from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise PanosuncgError(f"unreadable ({_first_line(exc)})", src.display(rel)) from None


def read_array(src: Source, rel: str, shapes: tuple[tuple[int, ...], ...], limit: int) -> np.ndarray:
    """Pixels of the depth file ``rel`` as stored (no pickle; EXR channel "Y" must be FLOAT).

    The file is read once (at most ``limit`` bytes), its header checked again against
    ``shapes``, and the pixels decoded from those same bytes, so a file replaced after
    validation is refused rather than decoded.
    """
    try:
        data = src.read_bytes(rel, limit)
        header = npy_header(io.BytesIO(data), len(data)) if rel.endswith(".npy") else exr_header(io.BytesIO(data))
        if header.shape not in shapes:
            raise PanosuncgError(f"shape {header.shape}, expected {' or '.join(map(str, shapes))}")
        if rel.endswith(".npy"):
            with _NPY_PARSE:
                return np.load(io.BytesIO(data), allow_pickle=False)
        return _read_exr_y(io.BytesIO(data))
    except PanosuncgError as exc:
        raise PanosuncgError(exc.message, exc.path or src.display(rel)) from None
    except (ValueError, OSError, EOFError) as exc:
        raise PanosuncgError(f"unreadable ({_first_line(exc)})", src.display(rel)) from None


def _read_exr_y(f: BinaryIO) -> np.ndarray:
    import OpenEXR

    try:
        with OpenEXR.File(f, separate_channels=True) as exr:
            return exr.channels()["Y"].pixels
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError
        raise PanosuncgError(f"unreadable or truncated EXR ({_first_line(exc)})") from None


def _first_line(exc: BaseException) -> str:
    s = str(exc)
    return s.splitlines()[0] if s else type(exc).__name__
