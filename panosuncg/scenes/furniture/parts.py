"""Furniture parts: the :class:`Item` they make up, and part meshes beyond plain boxes.

Bevelled (chamfered) boards, legs, handles, rounded cushions and ellipsoids. Same
conventions as :mod:`panosuncg.scenes.geom`: ``(vertices float64 [N, 3], faces int64
[M, 3])``, z up, metres, closed and outward-wound, so every part is a solid for the
intersection checks. An item's local frame: x across the width (centred), y across the
depth (centred, the back at +y faces the wall), z up from the floor.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from panosuncg.scenes.geom import Mesh, rotz, transform

__all__ = ["Item", "bevel_box", "board", "cushion", "ellipsoid", "four_legs", "handle", "leg", "quarter_turned",
           "rotate_x", "uniform"]


@dataclass
class Item:
    """A piece of furniture in its local frame: ``parts`` maps a material slot to meshes."""

    cls: str
    parts: dict[str, list[Mesh]] = field(default_factory=dict)
    _bounds: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False, compare=False)

    def add(self, slot: str, mesh: Mesh) -> Item:
        self.parts.setdefault(slot, []).append(mesh)
        self._bounds = None
        return self

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Local bounding box (lo [3], hi [3]), cached until the next :meth:`add`."""
        if self._bounds is None:
            v = np.concatenate([m[0] for ms in self.parts.values() for m in ms])
            self._bounds = (v.min(0), v.max(0))
        return self._bounds


def uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """One draw in [lo, hi) (the builders' random sizes and offsets)."""
    return float(rng.uniform(lo, hi))

_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)


@functools.cache
def _bevel_topology() -> np.ndarray:
    """Faces [44, 3] of the chamfered box on the 24 vertices of :func:`bevel_box` (outward)."""
    from scipy.spatial import ConvexHull

    v = _bevel_vertices(np.zeros(3), np.ones(3), 0.3)
    f = ConvexHull(v).simplices.astype(np.int64)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.einsum("ij,ij->i", n, tri.mean(1)) < 0
    f[flip] = f[flip][:, ::-1]
    f.setflags(write=False)
    return f


_CORNER_SIGNS = np.repeat(_SIGNS, 3, axis=0)  # [24, 3]
_PULL = np.tile(1.0 - np.eye(3), (8, 1))  # [24, 3]: the two axes each vertex is pulled in along


def _bevel_vertices(c: np.ndarray, h: np.ndarray, r: float) -> np.ndarray:
    """Three vertices per corner, each pulled in by ``r`` along two of the axes: [24, 3]."""
    return c + _CORNER_SIGNS * (h - _PULL * r)


@functools.cache
def _unit_sphere(subdivisions: int) -> Mesh:
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    v, f = np.asarray(s.vertices, dtype=np.float64), np.asarray(s.faces, dtype=np.int64)
    v.setflags(write=False)
    f.setflags(write=False)
    return v, f


def ellipsoid(center, radii, subdivisions: int = 1) -> Mesh:
    """Icosphere scaled to an ellipsoid (the unit sphere is built once per subdivision level)."""
    v, f = _unit_sphere(subdivisions)
    return v * np.asarray(radii, dtype=np.float64) + np.asarray(center, dtype=np.float64), f.copy()


def bevel_box(lo, hi, r: float) -> Mesh:
    """Axis-aligned box from ``lo`` to ``hi`` with all 12 edges chamfered by ``r`` (44 triangles).

    ``r`` is clipped to just under half the smallest side, so thin boards stay valid.
    """
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    h = (hi - lo) / 2
    r = float(min(r, 0.45 * h.min()))
    if r <= 1e-4:
        from panosuncg.scenes.geom import box

        return box(lo, hi)
    return _bevel_vertices((lo + hi) / 2, h, r), _bevel_topology().copy()


def board(x0, y0, z0, x1, y1, z1, r: float = 0.006) -> Mesh:
    """A part: a box from (x0, y0, z0) to (x1, y1, z1) with edges chamfered by ``r`` (m)."""
    return bevel_box((x0, y0, z0), (x1, y1, z1), r)


def leg(x: float, y: float, half: float, z0: float, z1: float) -> Mesh:
    """A square leg of half-width ``half`` centred on (x, y), from ``z0`` to ``z1``."""
    return board(x - half, y - half, z0, x + half, y + half, z1)


def four_legs(item: Item, slot: str, dx: float, dy: float, half: float, z0: float, z1: float) -> Item:
    """Square legs at (+-dx, +-dy), added in the order (-,-), (-,+), (+,-), (+,+)."""
    for sx in (-1, 1):
        for sy in (-1, 1):
            item.add(slot, leg(sx * dx, sy * dy, half, z0, z1))
    return item


def handle(x0: float, x1: float, front: float, proud: float, z0: float, z1: float, r: float = 0.006) -> Mesh:
    """A handle or pull on a front at local y = ``front``, standing ``proud`` (m) out of it (towards -y)."""
    return board(x0, front - proud, z0, x1, front, z1, r)


def rotate_x(mesh: Mesh, theta: float) -> Mesh:
    """``mesh`` rotated by ``theta`` (rad) about the local x axis."""
    c, s = np.cos(theta), np.sin(theta)
    return transform(mesh, np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]), (0.0, 0.0, 0.0))


def quarter_turned(item: Item) -> Item:
    """The item turned a quarter (its long side becomes its back), for beds along a wall."""
    R = rotz(-np.pi / 2)
    return Item(item.cls, {k: [transform(m, R, (0.0, 0.0, 0.0)) for m in ms] for k, ms in item.parts.items()})


def cushion(x0, y0, z0, x1, y1, z1, sections: int = 2) -> Mesh:
    """A soft cushion: a box with strongly rounded (twice chamfered) edges, closed."""
    lo, hi = np.array([x0, y0, z0], float), np.array([x1, y1, z1], float)
    h = (hi - lo) / 2
    r = 0.35 * h.min()
    v, f = _unit_sphere(sections)
    # squash a sphere onto the box (clip), then round its edges by r
    core = np.clip(v * 4.0, -1, 1) * (h - r)
    return core + v * r + (lo + hi) / 2, f.copy()
