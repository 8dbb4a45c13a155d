"""Read a user's mesh file into plain parts, as distributed (no cleaning up beforehand).

Wavefront OBJ is normalised before trimesh parses it: tabs become spaces and relative
(negative) ``f`` indices become absolute ones, which trimesh's parser gets wrong. MTL
``Ke`` (emitted radiance) is read from the material; glTF ``emissiveFactor`` (scaled by
``KHR_materials_emissive_strength`` where present) and ``alphaMode MASK`` likewise.
Vertices that are not finite are reported: the triangles using them are dropped, with
a warning, never silently.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError

# Radiance of an emissiveFactor of 1 (glTF gives emission relative to an unspecified unit).
GLTF_EMISSIVE_RADIANCE = 30.0
MAX_TEXTURE = 512


@dataclass
class Part:
    """One mesh node of the file, in the file's own frame and units.

    Attributes:
        name: node name (labels come from it), geom: geometry name.
        vertices: float64 [N, 3], the node transform applied; faces: int64 [M, 3].
        uv: float64 [N, 2] with v down (image rows), or None.
        color: sRGB [0, 1]; texture: uint8 [h, w, 3] (or [h, w, 4] with a binary alpha
            for a cut-out material), or None; material_key: parts sharing it share a material.
        emission: linear RGB radiance or None.
        extras: glTF mesh extras (our own ``semantic``/``instance`` labels).
    """

    name: str
    geom: str
    vertices: np.ndarray
    faces: np.ndarray
    uv: np.ndarray | None
    color: tuple[float, float, float]
    texture: np.ndarray | None
    material_key: int
    emission: tuple[float, float, float] | None
    extras: dict = field(default_factory=dict)


def normalise_obj(text: str) -> str:
    """OBJ text with tabs as spaces and relative face/line indices made absolute (1-based)."""
    text = text.replace("\t", " ")
    if not re.search(r"^\s*[fl]\s[^\n]*-\d", text, re.MULTILINE):
        return text
    counts = {"v": 0, "vt": 0, "vn": 0}
    kinds = ("v", "vt", "vn")
    out = []
    for line in text.splitlines():
        s = line.lstrip()
        key = s.split(" ", 1)[0]
        if key in counts:
            counts[key] += 1
        elif key in ("f", "l") and "-" in s:
            toks = s.split()[1:]
            fixed = []
            for tok in toks:
                idx = tok.split("/")
                for k, x in enumerate(idx):
                    if x.startswith("-") and x[1:].isdigit():
                        idx[k] = str(counts[kinds[k]] + 1 + int(x))
                fixed.append("/".join(idx))
            line = key + " " + " ".join(fixed)
        out.append(line)
    return "\n".join(out) + "\n"


def _floats(x, n: int = 3) -> np.ndarray | None:
    try:
        a = np.asarray([float(c) for c in np.ravel(x)][:n], dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return a if len(a) == n and np.all(np.isfinite(a)) else None


def _image(img, mask_cutoff: float | None) -> np.ndarray:
    if max(img.size) > MAX_TEXTURE:
        img = img.resize((min(MAX_TEXTURE, img.size[0]), min(MAX_TEXTURE, img.size[1])))
    if mask_cutoff is None:
        return np.asarray(img.convert("RGB"), dtype=np.uint8)
    rgba = np.array(img.convert("RGBA"), dtype=np.uint8)
    rgba[..., 3] = np.where(rgba[..., 3] >= round(255 * mask_cutoff), 255, 0)
    return rgba


def _visual(geom) -> tuple[tuple[float, float, float], np.ndarray | None, tuple | None, bool]:
    """(colour, texture, emission, texture is usable) of a trimesh geometry."""
    vis = geom.visual
    color, tex, emission = (0.7, 0.7, 0.7), None, None
    mat = getattr(vis, "material", None)
    if mat is not None:
        cutoff = None
        if str(getattr(mat, "alphaMode", None) or "").upper() == "MASK":
            c = getattr(mat, "alphaCutoff", None)
            cutoff = 0.5 if c is None else float(c)
        img = getattr(mat, "baseColorTexture", None) or getattr(mat, "image", None)
        if img is not None and getattr(vis, "uv", None) is not None:
            tex = _image(img, cutoff)
        c = getattr(mat, "baseColorFactor", None)
        if c is None:
            c = getattr(mat, "main_color", None)
        if c is not None:
            c = np.asarray(c, dtype=np.float64)[:3]
            color = tuple(float(x) for x in (c / 255.0 if c.max() > 1.0 else c))
        kw = getattr(mat, "kwargs", None) or {}
        ke = _floats(kw.get("ke")) if "ke" in kw else None
        if ke is not None and ke.max() > 0:  # MTL Ke: radiance, as renderers read it
            emission = tuple(float(x) for x in ke)
        f = getattr(mat, "emissiveFactor", None)
        f = None if f is None else _floats(f)
        if f is not None and f.max() > 0.05:
            ext = (getattr(mat, "extensions", None) or {}).get("KHR_materials_emissive_strength", {})
            strength = float(ext.get("emissiveStrength", 1.0)) if isinstance(ext, dict) else 1.0
            emission = tuple(float(x) * GLTF_EMISSIVE_RADIANCE * strength for x in f)
    elif getattr(vis, "kind", None) in ("face", "vertex"):
        color = tuple(float(x) for x in np.asarray(vis.main_color, dtype=np.float64)[:3] / 255.0)
    return color, tex, emission, tex is not None


def read_parts(path: str | os.PathLike, warn: Callable[[str], None]) -> list[Part]:
    """The triangle mesh nodes of ``path`` (glb/gltf/obj/ply/stl/off/... anything trimesh reads).

    Raises:
        PanosuncgError: unreadable file, no triangles, or only non-finite vertices.
    """
    import trimesh

    path = Path(path)
    ext = path.suffix.lower()
    try:
        if ext == ".obj":
            text = normalise_obj(path.read_text(encoding="utf-8", errors="replace"))
            loaded = trimesh.load(io.BytesIO(text.encode()), file_type="obj", force="scene", split_objects=True, process=False,
                                  resolver=trimesh.resolvers.FilePathResolver(str(path)))
        else:
            loaded = trimesh.load(str(path), force="scene", process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types
        raise PanosuncgError(f"cannot load mesh ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})",
                             path) from None
    parts: list[Part] = []
    dropped = total = 0
    for node in loaded.graph.nodes_geometry:
        T, gname = loaded.graph[node]
        geom = loaded.geometry[gname]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        v = np.asarray(geom.vertices, dtype=np.float64)
        f = np.asarray(geom.faces, dtype=np.int64)
        total += len(f)
        bad = ~np.isfinite(v).all(axis=1)
        used = None
        if bad.any():
            keep = ~bad[f].any(axis=1)
            dropped += int((~keep).sum())
            f = f[keep]
            if len(f) == 0:
                continue
            used, f = np.unique(f, return_inverse=True)  # drop the bad vertices: ray casting needs finite bounds
            f = f.reshape(-1, 3)
            v = v[used]
        if not np.allclose(T, np.eye(4)):
            v = v @ T[:3, :3].T + T[:3, 3]
        color, tex, emission, textured = _visual(geom)
        uv = None
        if textured:
            uv = np.asarray(geom.visual.uv, dtype=np.float64)
            uv = uv[used] if used is not None else uv.copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # trimesh's v is up, ours (image rows) down
        key = id(getattr(geom.visual, "material", None)) or id(geom)
        parts.append(Part(str(node), str(gname), v, f, uv, color, tex, key, emission, dict(geom.metadata or {})))
    if dropped:
        warn(f"{path.name}: {dropped} of {total} triangles use non-finite (NaN/inf) vertices and were dropped")
    if not parts:
        why = "only non-finite (NaN/inf) vertices" if dropped else "no triangle meshes"
        raise PanosuncgError(f"{why} in file", path)
    return parts
