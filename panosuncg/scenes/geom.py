"""Small mesh builders (numpy, z-up world, metres) and world-scale UVs.

Meshes are plain ``(vertices float64 [N, 3], faces int64 [M, 3])`` pairs with
counter-clockwise (outward) winding.
"""

from __future__ import annotations

import numpy as np

_BOX_CORNERS = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=np.float64,
)
_BOX_FACES = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]],
    dtype=np.int64,
)

Mesh = tuple[np.ndarray, np.ndarray]


def boxes(lo: np.ndarray, hi: np.ndarray) -> Mesh:
    """Axis-aligned boxes from corners ``lo``/``hi`` [K, 3] -> one mesh of 8K vertices, 12K faces."""
    lo = np.atleast_2d(np.asarray(lo, dtype=np.float64))
    hi = np.atleast_2d(np.asarray(hi, dtype=np.float64))
    v = lo[:, None, :] + _BOX_CORNERS[None] * (hi - lo)[:, None, :]
    f = _BOX_FACES[None] + 8 * np.arange(len(lo))[:, None, None]
    return v.reshape(-1, 3), f.reshape(-1, 3)


def box(lo, hi) -> Mesh:
    """One axis-aligned box between corners ``lo`` and ``hi`` (3-vectors)."""
    return boxes(np.asarray(lo, float)[None], np.asarray(hi, float)[None])


def cylinder(center_xy, z0: float, z1: float, r0: float, r1: float | None = None,
             sections: int = 16, scale_y: float = 1.0) -> Mesh:
    """Closed (possibly tapered, elliptic) cylinder along z from ``z0`` to ``z1``."""
    r1 = r0 if r1 is None else r1
    a = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a) * scale_y], axis=1)
    cx, cy = center_xy
    bottom = np.column_stack([cx + r0 * ring[:, 0], cy + r0 * ring[:, 1], np.full(sections, z0)])
    top = np.column_stack([cx + r1 * ring[:, 0], cy + r1 * ring[:, 1], np.full(sections, z1)])
    v = np.vstack([bottom, top, [[cx, cy, z0], [cx, cy, z1]]])
    i = np.arange(sections)
    j = (i + 1) % sections
    cb, ct = 2 * sections, 2 * sections + 1
    side = np.concatenate([np.stack([i, j, j + sections], 1), np.stack([i, j + sections, i + sections], 1)])
    caps = np.concatenate([np.stack([np.full(sections, cb), j, i], 1),
                           np.stack([np.full(sections, ct), i + sections, j + sections], 1)])
    return v, np.concatenate([side, caps]).astype(np.int64)


def quad(p0, du, dv) -> Mesh:
    """Rectangle with corner ``p0`` and edges ``du``, ``dv``; normal = du x dv."""
    p0, du, dv = (np.asarray(x, dtype=np.float64) for x in (p0, du, dv))
    v = np.array([p0, p0 + du, p0 + du + dv, p0 + dv])
    return v, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)


def concat(meshes: list[Mesh]) -> Mesh:
    """Concatenate meshes into one (faces re-indexed)."""
    meshes = [m for m in meshes if len(m[1])]
    if not meshes:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    offs = np.cumsum([0] + [len(v) for v, _ in meshes[:-1]])
    return (np.concatenate([v for v, _ in meshes]),
            np.concatenate([f + o for (_, f), o in zip(meshes, offs, strict=True)]))


def rotz(theta: float) -> np.ndarray:
    """[3, 3] rotation about +z by ``theta`` radians (rounded, so quarter turns are exact)."""
    c, s = np.round(np.cos(theta), 12), np.round(np.sin(theta), 12)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(mesh: Mesh, R: np.ndarray, t) -> Mesh:
    """Apply ``x -> R x + t`` to a mesh."""
    v, f = mesh
    return v @ R.T + np.asarray(t, dtype=np.float64), f


def world_uv(vertices: np.ndarray, faces: np.ndarray, size_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split vertices per face and give them box-projected, world-scale UVs.

    Each face is projected along the world axis closest to its normal: floors and
    ceilings use (x, y), walls (y, -z) or (x, -z) so that image rows go down with
    height. One UV unit spans ``size_m`` metres, so texel density is the same
    everywhere.

    Returns:
        vertices float32 [3M, 3], faces int32 [M, 3] (= arange), uv float32 [3M, 2].
    """
    tri = vertices[faces]  # [M, 3, 3]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    axis = np.argmax(np.abs(n), axis=1)
    p = tri.reshape(-1, 3)
    ax = np.repeat(axis, 3)
    uv = np.empty((len(p), 2))
    uv[:, 0] = np.where(ax == 0, p[:, 1], p[:, 0])
    uv[:, 1] = np.where(ax == 2, p[:, 1], -p[:, 2])
    m = len(faces)
    return (p.astype(np.float32), np.arange(3 * m, dtype=np.int32).reshape(m, 3),
            (uv / size_m).astype(np.float32))
