"""``dataset.json``: the manifest of a built dataset (SPEC section 5), schema version 1.

Keys (all always present)::

    {
      "schema": 1,
      "generator": {"name": "panosuncg", "version": "0.1.0"},
      "config": {...},                 # the full BuildConfig (panosuncg.dataset.config)
      "resolved": {"scene": {...}, "trajectory": {...}},  # SceneConfig / TrajectoryConfig
                                       # the build used, presets expanded
      "classes": [{"id": 0, "name": "unknown"}, ...],     # semantic class table
      "splits": {"train": ["scene_00000", ...], "val": [...], "test": [...]},
      "scenes": {"scene_00000": {"seed": 0, "split": "train",
                                 "trajectories": ["traj_00", ...]}},
      "trajectories": {"scene_00000/traj_00": {"frames": 8, "height": 64, "width": 128,
                                              "camera": "equirect"}},
      "modalities": ["rgb", "depth", "normal", "semantic", "instance"],
      "files": {"scene_00000/traj_00/rgb/000000.png": "<sha256 hex>", ...}
    }

``files`` lists every file of the dataset except ``dataset.json`` itself, by path
relative to the dataset root with ``/`` separators. For ``camera = "cubemap"`` frames
are ``height/2 x 3*height`` strips of six faces (``width`` = 6 * face size) in the
paper's order. The manifest holds no timings or host names, so two builds of the same
config give byte-identical manifests when their files are identical.

Reading (:func:`read_manifest`) validates the structure, not the files it lists; the
layout helpers (:func:`frame_path`, :func:`list_frames`, :func:`split_scenes`, ...) find
the frame files. Every reader raises :class:`PanosuncgError` naming the file or key and
what is wrong.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from panosuncg import __version__
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_json

SCHEMA_VERSION = 1
MANIFEST = "dataset.json"
KEYS = ("schema", "generator", "config", "resolved", "classes", "splits", "scenes", "trajectories", "modalities", "files")


def make_manifest(
    config: dict,
    resolved: dict,
    classes: list[dict],
    splits: dict[str, list[str]],
    scenes: dict[str, dict],
    trajectories: dict[str, dict],
    modalities: list[str],
    files: dict[str, str],
) -> dict:
    """Assemble a schema-1 manifest (see module docstring); ``files`` is sorted by path."""
    return {
        "schema": SCHEMA_VERSION,
        "generator": {"name": "panosuncg", "version": __version__},
        "config": config,
        "resolved": resolved,
        "classes": classes,
        "splits": {k: list(splits.get(k, [])) for k in ("train", "val", "test")},
        "scenes": scenes,
        "trajectories": trajectories,
        "modalities": list(modalities),
        "files": dict(sorted(files.items())),
    }


def _read_keys(dataset: str | os.PathLike) -> dict:
    """Load ``DATASET/dataset.json`` and check it is a mapping with every key and schema 1."""
    path = Path(dataset) / MANIFEST
    m = read_json(path)
    missing = [k for k in KEYS if k not in m]
    if missing:
        raise PanosuncgError(f"manifest lacks keys {missing}", path)
    if m["schema"] != SCHEMA_VERSION:
        raise PanosuncgError(f"manifest schema {m['schema']} is not supported (expected {SCHEMA_VERSION})", path)
    return m


SPLITS = ("train", "val", "test")
EXT = {"rgb": "png", "depth": "exr", "normal": "exr", "semantic": "png", "instance": "png"}
REQUIRED_MODALITIES = ("rgb", "depth")
CAMERAS = ("equirect", "cubemap")
_SHA = re.compile(r"^[0-9a-f]{64}$")
_FRAME = re.compile(r"([0-9]{6})\.(png|exr)")  # full match, ASCII digits


def _fail(key: str, what: str, path: Path) -> PanosuncgError:
    return PanosuncgError(f"'{key}' {what}", path)


def _is_int(x, lo: int = 0) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= lo


def read_manifest(root: str | os.PathLike) -> dict:
    """Load ``root/dataset.json`` and validate its structure (not the files it lists):
    :func:`_read_keys`, then the types
    and values of ``splits``, ``classes``, ``modalities``, ``trajectories`` and ``files``.

    Returns:
        The manifest dict; each trajectory entry gains ``"camera": "equirect"`` when absent.
    Raises:
        PanosuncgError naming the dotted key for a missing key, a wrong type or value,
        an unsupported schema version, or a trajectory whose scene is not in ``scenes``.
    """
    path = Path(root) / MANIFEST
    m = _read_keys(root)  # the writer's own check: JSON, every key present, schema version
    splits = m["splits"]
    if not isinstance(splits, dict) or set(splits) != set(SPLITS):
        raise _fail("splits", f"must map exactly {list(SPLITS)} to scene lists", path)
    for name, ids in splits.items():
        if not isinstance(ids, list) or not all(isinstance(s, str) and s for s in ids):
            raise _fail(f"splits.{name}", "must be a list of scene ids", path)
    classes = m["classes"]
    if not isinstance(classes, list) or not all(isinstance(c, dict) and _is_int(c.get("id")) and isinstance(c.get("name"), str) for c in classes):
        raise _fail("classes", 'must be a list of {"id": int >= 0, "name": str}', path)
    if len({c["id"] for c in classes}) != len(classes):
        raise _fail("classes", "has duplicate ids", path)
    mods = m["modalities"]
    if not isinstance(mods, list) or not set(REQUIRED_MODALITIES) <= set(mods) or not set(mods) <= set(EXT):
        raise _fail("modalities", f"must list {list(REQUIRED_MODALITIES)} and only names from {list(EXT)}", path)
    if not isinstance(m["scenes"], dict):
        raise _fail("scenes", "must be an object", path)
    trajs = m["trajectories"]
    if not isinstance(trajs, dict):
        raise _fail("trajectories", "must be an object", path)
    for key, info in trajs.items():
        parts = key.split("/")
        if len(parts) != 2 or not all(parts) or ".." in parts:
            raise _fail(f"trajectories.{key}", "key must be 'scene/traj'", path)
        if parts[0] not in m["scenes"]:
            raise _fail(f"trajectories.{key}", f"scene {parts[0]!r} is not in 'scenes'", path)
        if not isinstance(info, dict) or not all(_is_int(info.get(k), 1) for k in ("frames", "height", "width")):
            raise _fail(f"trajectories.{key}", "needs positive integers 'frames', 'height' and 'width'", path)
        info.setdefault("camera", "equirect")
        if info["camera"] not in CAMERAS:
            raise _fail(f"trajectories.{key}.camera", f"must be one of {list(CAMERAS)}", path)
    files = m["files"]
    if not isinstance(files, dict) or not all(isinstance(v, str) and _SHA.match(v) for v in files.values()):
        raise _fail("files", "must map relative paths to lowercase sha256 hex digests", path)
    return m


def read_split_file(root: str | os.PathLike, split: str) -> list[str]:
    """Scene ids listed in ``root/splits/<split>.txt`` (one per line, blank lines ignored)."""
    if split not in SPLITS:
        raise PanosuncgError(f"unknown split {split!r} (choose from {', '.join(SPLITS)})")
    path = Path(root) / "splits" / f"{split}.txt"
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PanosuncgError(f"split {split!r} not found", path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PanosuncgError(f"unreadable split file ({exc})", path) from None
    return [s.strip() for s in text.splitlines() if s.strip()]


def split_scenes(root: str | os.PathLike, split: str, manifest: dict | None = None) -> list[str]:
    """Scene ids of ``split``, checked against the manifest's ``splits``.

    Raises:
        PanosuncgError for an unknown or missing split, or when ``splits/<split>.txt``
        and ``dataset.json`` disagree (a manifest mismatch).
    """
    manifest = read_manifest(root) if manifest is None else manifest
    scenes = read_split_file(root, split)
    if scenes != manifest["splits"][split]:
        raise PanosuncgError(
            f"manifest mismatch: splits/{split}.txt lists {scenes} but dataset.json splits.{split} lists "
            f"{manifest['splits'][split]}", Path(root) / "splits" / f"{split}.txt")
    return scenes


def scene_trajectories(manifest: dict, scene: str) -> list[str]:
    """Sorted trajectory ids of ``scene`` in the manifest (e.g. ``["traj_00", "traj_01"]``)."""
    return sorted(k.split("/")[1] for k in manifest["trajectories"] if k.split("/")[0] == scene)


def frame_path(root: str | os.PathLike, scene: str, traj: str, modality: str, index: int) -> Path:
    """Path of one frame file, e.g. ``root/scene_00000/traj_00/depth/000003.exr``."""
    return Path(root) / scene / traj / modality / f"{index:06d}.{EXT[modality]}"


def list_frames(root: str | os.PathLike, scene: str, traj: str, modalities=REQUIRED_MODALITIES) -> list[int]:
    """Sorted indices of the frames on disk that have a file for every one of ``modalities``.

    Raises:
        PanosuncgError if the trajectory directory does not exist, or naming the first
        file that one modality has and another lacks.
    """
    tdir = Path(root) / scene / traj
    if not tdir.is_dir():
        raise PanosuncgError("trajectory directory not found", tdir)
    found: dict[str, set[int]] = {}
    for mod in modalities:
        try:
            names = os.listdir(tdir / mod)
        except FileNotFoundError:
            names = []
        found[mod] = {int(m.group(1)) for m in map(_FRAME.fullmatch, names) if m and m.group(2) == EXT[mod]}
    every = set().union(*found.values())
    for mod in modalities:
        lacking = sorted(every - found[mod])
        if lacking:
            raise PanosuncgError(f"frame {lacking[0]:06d} missing from {scene}/{traj}", frame_path(root, scene, traj, mod, lacking[0]))
    return sorted(every)
