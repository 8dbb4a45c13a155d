"""Reading a submission safely: a directory or a ``.zip`` of one (SPEC section 6).

Nothing is ever extracted: zip members are read straight from the archive after
every entry name has been checked (no absolute paths, no ``..``, no links, no
encryption, no duplicates, bounded entry count and expanded size). Directory
submissions may not contain symbolic links. ``.npy`` files are parsed header
first (never with pickle) so shape, dtype and truncation are known before any
pixel is read.
"""

from __future__ import annotations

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
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from panosuncg.bench.problems import Problems
from panosuncg.errors import PanosuncgError

META = "meta.json"
_DRIVE_RE = re.compile(r"^[A-Za-z]:")


class Meta(BaseModel):
    """``meta.json``: extra keys (paper, url, notes, ...) are kept as given."""

    model_config = ConfigDict(extra="allow")

    method: str = Field(min_length=1)
    depth_scale: Literal["relative", "metric"]


class Source:
    """Read-only view of a submission's regular files, by ``/``-separated relative path."""

    kind: str
    label: str
    files: dict[str, int]  # relative path -> size in bytes

    def display(self, rel: str) -> str:
        raise NotImplementedError

    def open(self, rel: str) -> BinaryIO:
        raise NotImplementedError

    def read_bytes(self, rel: str) -> bytes:
        with self.open(rel) as f:
            return f.read()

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
                elif stat.S_ISREG(st.st_mode):
                    self.files[rel] = st.st_size
                elif not stat.S_ISDIR(st.st_mode):
                    problems.add(self.display(rel), "is not a regular file")
            dirnames[:] = [d for d in dirnames if not os.path.islink(here / d)]

    def display(self, rel: str) -> str:
        return str(self.root / rel)

    def path(self, rel: str) -> Path:
        return self.root / rel

    def open(self, rel: str) -> BinaryIO:
        try:
            return open(self.root / rel, "rb")
        except OSError as exc:
            raise PanosuncgError(f"unreadable ({exc.strerror})", self.display(rel)) from None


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

    def read_bytes(self, rel: str) -> bytes:
        try:
            with self.open(rel) as f:
                return f.read()
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
            raise PanosuncgError(f"corrupt archive entry ({exc})", self.display(rel)) from None

    def close(self) -> None:
        self.zf.close()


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
        return Meta.model_validate(json.loads(src.read_bytes(META).decode("utf-8")))
    except PanosuncgError as exc:
        problems.add(exc.path or src.display(META), exc.message)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        problems.add(src.display(META), f"invalid JSON ({exc})")
    except ValidationError as exc:
        for e in exc.errors():
            loc = ".".join(str(x) for x in e["loc"]) or "(top level)"
            problems.add(src.display(META), f"{loc}: {e['msg']}")
    return None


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


def exr_header(f: BinaryIO | str) -> ArrayHeader:
    """Size of an EXR's data window as an [H, W] header (the pixel type is checked on reading)."""
    import OpenEXR

    try:
        with OpenEXR.File(f, header_only=True) as exr:
            lo, hi = exr.header()["dataWindow"]
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError
        raise PanosuncgError(f"unreadable EXR ({_first_line(exc)})") from None
    return ArrayHeader((int(hi[1] - lo[1] + 1), int(hi[0] - lo[0] + 1)), np.dtype(np.float32))


def read_header(src: Source, rel: str) -> ArrayHeader:
    """Header of the depth file ``rel`` (``.npy`` or ``.exr``); errors name the file."""
    try:
        with src.open(rel) as f:
            if rel.endswith(".npy"):
                return npy_header(f, src.files[rel])
            return exr_header(str(src.path(rel)) if isinstance(src, DirSource) else f)
    except PanosuncgError as exc:
        raise PanosuncgError(exc.message, exc.path or src.display(rel)) from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise PanosuncgError(f"unreadable ({exc})", src.display(rel)) from None


def read_array(src: Source, rel: str) -> np.ndarray:
    """Pixels of the depth file ``rel`` as stored (no pickle; EXR channel "Y" must be FLOAT)."""
    try:
        if rel.endswith(".npy"):
            f = src.path(rel) if isinstance(src, DirSource) else io.BytesIO(src.read_bytes(rel))
            with _NPY_PARSE:
                return np.load(f, allow_pickle=False)
        return _read_exr_y(str(src.path(rel)) if isinstance(src, DirSource) else io.BytesIO(src.read_bytes(rel)))
    except PanosuncgError as exc:
        raise PanosuncgError(exc.message, exc.path or src.display(rel)) from None
    except (ValueError, OSError, EOFError) as exc:
        raise PanosuncgError(f"unreadable ({_first_line(exc)})", src.display(rel)) from None


def _read_exr_y(f) -> np.ndarray:
    import OpenEXR

    try:
        with OpenEXR.File(f, separate_channels=True) as exr:
            chans = exr.channels()
            if "Y" not in chans:
                raise PanosuncgError(f"EXR has no 'Y' channel (has {sorted(chans)})")
            return chans["Y"].pixels
    except PanosuncgError:
        raise
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError
        raise PanosuncgError(f"unreadable or truncated EXR ({_first_line(exc)})") from None


def _first_line(exc: BaseException) -> str:
    s = str(exc)
    return s.splitlines()[0] if s else type(exc).__name__
