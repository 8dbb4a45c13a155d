"""Procedural furniture built from parts, and its placement by room-type rules.

Builders return an :class:`Item` in a local frame: x across the width (centred),
y across the depth (centred, the back at +y faces the wall), z up from the floor.
:class:`RoomFurnisher` places items in one room against walls, in the open, or on
top of other items, and rejects a pose if the item's footprint (the exact
axis-aligned extent of its rotated geometry) leaves the room's free floor, or meets
another item or a keep-out zone in an overlapping height range. Keep-outs are the
door approaches, a >= 1 m corridor from every door to the room's free centre, the
centre itself, and the window reveals, so walkable space and door access stay clear.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry import box as box2

from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.geom import Mesh, concat, cylinder, rotz, transform
from panosuncg.scenes.layout import Plan
from panosuncg.scenes.materials import MaterialLibrary
from panosuncg.scenes.model import Room, SceneObject, make_object
from panosuncg.scenes.parts import BB, cushion, ellipsoid

CORRIDOR_WIDTH = 1.05
CENTRE_RADIUS = 0.45
GAP = 0.012  # minimum distance between items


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


@dataclass
class Placed:
    """An item placed in the world: ``x_world = R @ x_local + origin``."""

    item: Item
    R: np.ndarray
    origin: np.ndarray
    footprint: Polygon
    z0: float
    z1: float


def B(x0, y0, z0, x1, y1, z1, r: float = 0.006) -> Mesh:
    """A part: a box with chamfered edges (``r`` metres, clipped for thin boards)."""
    return BB(x0, y0, z0, x1, y1, z1, r)


def _u(rng, a, b) -> float:
    return float(rng.uniform(a, b))


# ----------------------------------------------------------------------------- builders

def bed(rng, frame_slot: str) -> Item:
    w = float(rng.choice([0.9, 1.2, 1.4, 1.6, 1.8])) + _u(rng, -0.02, 0.05)
    L = _u(rng, 1.95, 2.15)
    fh, mh = _u(rng, 0.22, 0.34), _u(rng, 0.16, 0.26)
    hb = fh + mh + _u(rng, 0.35, 0.75)
    it = Item("bed")
    it.add(frame_slot, B(-w / 2, -L / 2, 0.07, w / 2, L / 2 - 0.06, fh))
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (w / 2 - 0.05), sy * (L / 2 - 0.12)
            it.add(frame_slot, B(x - 0.035, y - 0.035, 0.0, x + 0.035, y + 0.035, 0.07))
    it.add(frame_slot, B(-w / 2 - 0.03, L / 2 - 0.06, 0.0, w / 2 + 0.03, L / 2, hb))
    top = fh + mh
    it.add("bedding", B(-w / 2 + 0.02, -L / 2 + 0.02, fh, w / 2 - 0.02, L / 2 - 0.08, top, r=0.04))
    cover = _u(rng, 0.55, 0.75)
    it.add("fabric_a", B(-w / 2 - 0.01, -L / 2 + 0.005, fh + 0.06, w / 2 + 0.01, -L / 2 + cover * L, top + 0.03))
    n = 1 if w < 1.3 else 2
    pw = min(0.6, (w - 0.1) / n - 0.04)
    for k in range(n):
        cx = -w / 2 + (k + 0.5) * w / n
        it.add("bedding", cushion(cx - pw / 2, L / 2 - 0.48, top, cx + pw / 2, L / 2 - 0.12, top + _u(rng, 0.1, 0.16)))
    return it


def nightstand(rng, slot: str) -> Item:
    w, d, h = _u(rng, 0.4, 0.55), _u(rng, 0.35, 0.45), _u(rng, 0.45, 0.6)
    it = Item("nightstand").add(slot, B(-w / 2, -d / 2 + 0.015, 0.0, w / 2, d / 2, h - 0.025))
    it.add(slot, B(-w / 2 - 0.01, -d / 2 + 0.005, h - 0.025, w / 2 + 0.01, d / 2, h))
    it.add("paint", B(-w / 2 + 0.02, -d / 2, h * 0.45, w / 2 - 0.02, -d / 2 + 0.015, h - 0.05))
    it.add("metal", B(-0.05, -d / 2 - 0.02, h * 0.7, 0.05, -d / 2, h * 0.7 + 0.015))
    return it


def wardrobe(rng, slot: str) -> Item:
    w, d, h = _u(rng, 0.9, 2.0), _u(rng, 0.55, 0.62), _u(rng, 1.9, 2.2)
    it = Item("wardrobe").add(slot, B(-w / 2, -d / 2 + 0.02, 0.0, w / 2, d / 2, h))
    n = max(2, int(round(w / 0.5)))
    front = slot if rng.random() < 0.5 else "paint"
    for k in range(n):
        x0 = -w / 2 + k * w / n + 0.003
        x1 = -w / 2 + (k + 1) * w / n - 0.003
        it.add(front, B(x0, -d / 2, 0.06, x1, -d / 2 + 0.02, h - 0.02))
        hx = x1 - 0.05 if k % 2 == 0 else x0 + 0.05
        it.add("metal", B(hx - 0.01, -d / 2 - 0.03, h * 0.45, hx + 0.01, -d / 2, h * 0.45 + 0.25))
    return it


def bookshelf(rng, slot: str) -> tuple[Item, Item]:
    """A bookshelf and, as a separate item, the books on its shelves."""
    w, d, h = _u(rng, 0.6, 1.2), _u(rng, 0.28, 0.36), _u(rng, 1.1, 2.0)
    s = 0.02
    it = Item("bookshelf")
    it.add(slot, B(-w / 2, -d / 2, 0.0, -w / 2 + s, d / 2, h))
    it.add(slot, B(w / 2 - s, -d / 2, 0.0, w / 2, d / 2, h))
    it.add(slot, B(-w / 2 + s, -d / 2, h - s, w / 2 - s, d / 2, h))
    it.add(slot, B(-w / 2 + s, -d / 2, 0.0, w / 2 - s, d / 2, 0.08))
    it.add(slot, B(-w / 2 + s, d / 2 - 0.01, 0.08, w / 2 - s, d / 2, h - s))
    levels = max(2, int((h - 0.1) / _u(rng, 0.3, 0.38)))
    zs = np.linspace(0.08, h - s, levels + 1)
    for z in zs[1:-1]:
        it.add(slot, B(-w / 2 + s, -d / 2, z - s, w / 2 - s, d / 2 - 0.01, z))
    lo, hi = [], []
    for a, b in zip(zs[:-1], zs[1:], strict=True):
        cav = b - s - a if b < h - s else b - a
        x = -w / 2 + s + 0.003
        end = w / 2 - s - 0.003
        while True:
            bw = _u(rng, 0.015, 0.05)
            if rng.random() < 0.12:  # a gap
                x += _u(rng, 0.05, 0.2)
                continue
            if x + bw > end:
                break
            bh = min(cav - 0.02, _u(rng, 0.55, 0.92) * cav)
            bd = _u(rng, 0.14, d - 0.04)
            lo.append((x, d / 2 - 0.012 - bd, a + 0.001))
            hi.append((x + bw, d / 2 - 0.012, a + 0.001 + bh))
            x += bw + _u(rng, 0.0005, 0.004)
    books = Item("book")
    if lo:
        from panosuncg.scenes.geom import boxes

        books.add("books", boxes(np.array(lo), np.array(hi)))
    return it, books


def desk(rng, slot: str) -> Item:
    w, d, h = _u(rng, 1.0, 1.6), _u(rng, 0.6, 0.75), _u(rng, 0.72, 0.76)
    it = Item("desk").add(slot, B(-w / 2, -d / 2, h - 0.03, w / 2, d / 2, h))
    if rng.random() < 0.5:
        for sx in (-1, 1):
            for sy in (-1, 1):
                x, y = sx * (w / 2 - 0.05), sy * (d / 2 - 0.05)
                it.add("metal", B(x - 0.02, y - 0.02, 0.0, x + 0.02, y + 0.02, h - 0.03))
    else:
        for sx in (-1, 1):
            it.add(slot, B(sx * w / 2 - (0.025 if sx > 0 else 0), -d / 2 + 0.02, 0.0,
                           sx * w / 2 + (0.025 if sx < 0 else 0), d / 2 - 0.02, h - 0.03))
        it.add(slot, B(-w / 2 + 0.025, d / 2 - 0.04, 0.3, w / 2 - 0.025, d / 2 - 0.02, h - 0.03))
        if rng.random() < 0.6:
            it.add("paint", B(w / 2 - 0.45, -d / 2 + 0.03, 0.0, w / 2 - 0.025, d / 2 - 0.05, h - 0.032))
    return it


def chair(rng, slot: str, seat_slot: str) -> Item:
    w, d, sh = _u(rng, 0.42, 0.5), _u(rng, 0.42, 0.5), _u(rng, 0.44, 0.48)
    bh = _u(rng, 0.35, 0.5)
    it = Item("chair").add(seat_slot, B(-w / 2, -d / 2, sh - 0.05, w / 2, d / 2, sh))
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (w / 2 - 0.025), sy * (d / 2 - 0.025)
            it.add(slot, B(x - 0.018, y - 0.018, 0.0, x + 0.018, y + 0.018, sh - 0.05))
        it.add(slot, B(sx * (w / 2 - 0.025) - 0.018, d / 2 - 0.043, sh, sx * (w / 2 - 0.025) + 0.018, d / 2 - 0.007, sh + bh))
    it.add(seat_slot if rng.random() < 0.5 else slot, B(-w / 2 + 0.01, d / 2 - 0.04, sh + bh * 0.45, w / 2 - 0.01, d / 2 - 0.01, sh + bh))
    return it


def office_chair(rng, seat_slot: str) -> Item:
    w, d, sh = _u(rng, 0.46, 0.54), _u(rng, 0.46, 0.52), _u(rng, 0.45, 0.5)
    it = Item("chair")
    r = w / 2 + 0.03
    it.add("dark_metal", B(-r, -0.02, 0.03, r, 0.02, 0.07))
    it.add("dark_metal", B(-0.02, -r, 0.03, 0.02, r, 0.07))
    for x, y in ((-r, 0), (r, 0), (0, -r), (0, r)):
        it.add("dark_metal", cylinder((x * 0.93, y * 0.93), 0.0, 0.03, 0.025, sections=8))
    it.add("metal", cylinder((0, 0), 0.07, sh - 0.07, 0.025, sections=10))
    it.add(seat_slot, B(-w / 2, -d / 2, sh - 0.07, w / 2, d / 2, sh))
    it.add("dark_metal", B(-0.03, d / 2 - 0.02, sh - 0.05, 0.03, d / 2 + 0.02, sh + 0.2))
    it.add(seat_slot, B(-w / 2 + 0.02, d / 2, sh + 0.12, w / 2 - 0.02, d / 2 + 0.06, sh + _u(rng, 0.5, 0.65)))
    return it


def sofa(rng, seats: int, slot: str, cls: str = "sofa", compact: bool = False) -> Item:
    """Sofa (or armchair with ``seats=1``); ``compact``: slim arms, narrow seats, low back."""
    arm = 0.1 if compact else _u(rng, 0.1, 0.2)
    sw = _u(rng, 0.5, 0.55) if compact else _u(rng, 0.55, 0.7)
    w, d = seats * sw + 2 * arm, _u(rng, 0.8, 0.86) if compact else _u(rng, 0.82, 0.95)
    sh, bh, ah = _u(rng, 0.4, 0.46), _u(rng, 0.66, 0.72) if compact else _u(rng, 0.72, 0.9), _u(rng, 0.52, 0.6)
    bt = _u(rng, 0.16, 0.24)
    leg = _u(rng, 0.04, 0.12)
    it = Item(cls)
    it.add(slot, B(-w / 2, -d / 2, leg, w / 2, d / 2, sh - 0.12))
    it.add(slot, B(-w / 2, d / 2 - bt, sh - 0.12, w / 2, d / 2, bh))
    for sx in (-1, 1):
        it.add(slot, B(sx * w / 2 - (arm if sx > 0 else 0), -d / 2, sh - 0.12, sx * w / 2 + (arm if sx < 0 else 0), d / 2 - bt, ah))
    for k in range(seats):
        x0 = -w / 2 + arm + k * sw + 0.005
        it.add(slot, cushion(x0, -d / 2 + 0.01, sh - 0.12, x0 + sw - 0.01, d / 2 - bt, sh))
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (w / 2 - 0.06), sy * (d / 2 - 0.06)
            it.add("wood_dark", B(x - 0.025, y - 0.025, 0.0, x + 0.025, y + 0.025, leg))
    if rng.random() < 0.7:
        for k in range(int(rng.integers(1, seats + 1))):
            x0 = -w / 2 + arm + (k + 0.15) * sw
            it.add("fabric_b", cushion(x0, d / 2 - bt - 0.14, sh, x0 + 0.4, d / 2 - bt - 0.01, sh + 0.38))
    return it


def table(rng, kind: str, slot: str) -> Item:
    dims = {"coffee": ((0.8, 1.25), (0.5, 0.7), (0.38, 0.46)), "dining": ((1.1, 1.8), (0.75, 1.0), (0.73, 0.77)),
            "side": ((0.4, 0.55), (0.4, 0.55), (0.45, 0.6))}[kind]
    w, d, h = (_u(rng, *r) for r in dims)
    t = _u(rng, 0.025, 0.05)
    top_slot = slot if rng.random() < 0.75 else ("stone" if kind != "dining" else "white_paint")
    it = Item("table").add(top_slot, B(-w / 2, -d / 2, h - t, w / 2, d / 2, h))
    if kind == "side" and rng.random() < 0.5:
        it.add(slot, cylinder((0, 0), 0.0, 0.02, min(w, d) * 0.35))
        it.add(slot, cylinder((0, 0), 0.02, h - t, 0.03, sections=10))
        return it
    lt = _u(rng, 0.03, 0.05)
    inset = _u(rng, 0.03, 0.1)
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (w / 2 - inset - lt / 2), sy * (d / 2 - inset - lt / 2)
            it.add(slot, B(x - lt / 2, y - lt / 2, 0.0, x + lt / 2, y + lt / 2, h - t))
    if kind == "coffee" and rng.random() < 0.5:
        it.add(slot, B(-w / 2 + inset, -d / 2 + inset, 0.12, w / 2 - inset, d / 2 - inset, 0.14))
    return it


def cabinet(rng, kind: str, slot: str) -> Item:
    dims = {"sideboard": ((1.0, 1.8), (0.4, 0.5), (0.7, 0.9)), "tv": ((1.0, 1.7), (0.38, 0.48), (0.4, 0.55)),
            "dresser": ((0.8, 1.3), (0.42, 0.52), (0.7, 0.9)), "shoe": ((0.6, 1.1), (0.3, 0.38), (0.8, 1.1)),
            "filing": ((0.4, 0.9), (0.45, 0.55), (0.6, 1.2)), "tall": ((0.35, 0.5), (0.3, 0.38), (1.4, 1.8)),
            "vanity": ((0.6, 1.0), (0.44, 0.5), (0.8, 0.86)), "upper": ((0.6, 0.6), (0.33, 0.36), (0.65, 0.75))}[kind]
    w, d, h = (_u(rng, *r) for r in dims)
    return cabinet_box(rng, w, d, h, slot, drawers=kind in ("dresser", "filing"))


def cabinet_box(rng, w, d, h, slot, drawers=False, legs=None, base=0.0) -> Item:
    legs = (rng.random() < 0.4) if legs is None else legs
    z0 = base + (0.1 if legs else 0.0)
    front = "paint" if rng.random() < 0.5 else slot
    it = Item("cabinet").add(slot, B(-w / 2, -d / 2 + 0.02, z0, w / 2, d / 2, base + h))
    if legs:
        for sx in (-1, 1):
            for sy in (-1, 1):
                x, y = sx * (w / 2 - 0.04), sy * (d / 2 - 0.05)
                it.add("wood_dark", B(x - 0.02, y - 0.02, base, x + 0.02, y + 0.02, z0))
    if drawers:
        n = max(2, int((h - z0 + base) / 0.22))
        zs = np.linspace(z0 + 0.02, base + h - 0.02, n + 1)
        for a, b in zip(zs[:-1], zs[1:], strict=True):
            it.add(front, B(-w / 2 + 0.01, -d / 2, a + 0.003, w / 2 - 0.01, -d / 2 + 0.02, b - 0.003))
            it.add("metal", B(-0.07, -d / 2 - 0.025, (a + b) / 2 - 0.008, 0.07, -d / 2, (a + b) / 2 + 0.008))
    else:
        n = max(1, int(round(w / 0.5)))
        for k in range(n):
            x0, x1 = -w / 2 + k * w / n + 0.004, -w / 2 + (k + 1) * w / n - 0.004
            it.add(front, B(x0, -d / 2, z0 + 0.02, x1, -d / 2 + 0.02, base + h - 0.02))
            hx = x1 - 0.04 if k % 2 == 0 else x0 + 0.04
            zc = base + h - 0.12 if base > 0 or h < 1.2 else z0 + h * 0.45
            it.add("metal", B(hx - 0.008, -d / 2 - 0.025, zc - 0.06, hx + 0.008, -d / 2, zc + 0.06))
    return it


def counter(rng, length: float, with_cooktop: bool) -> Item:
    d, h = 0.6, _u(rng, 0.88, 0.92)
    body = "paint" if rng.random() < 0.6 else "wood_light"
    it = Item("counter")
    it.add("dark_metal", B(-length / 2, -d / 2 + 0.07, 0.0, length / 2, d / 2, 0.1))
    it.add(body, B(-length / 2, -d / 2 + 0.02, 0.1, length / 2, d / 2, h - 0.04))
    n = max(1, int(round(length / 0.6)))
    for k in range(n):
        x0, x1 = -length / 2 + k * length / n + 0.003, -length / 2 + (k + 1) * length / n - 0.003
        it.add(body, B(x0, -d / 2, 0.11, x1, -d / 2 + 0.02, h - 0.06))
        it.add("metal", B((x0 + x1) / 2 - 0.08, -d / 2 - 0.025, h - 0.14, (x0 + x1) / 2 + 0.08, -d / 2, h - 0.12))
    it.add("stone", B(-length / 2, -d / 2 - 0.02, h - 0.04, length / 2, d / 2, h))
    if with_cooktop:
        it.add("screen", B(length / 2 - 0.56, -d / 2 + 0.06, h - 0.01, length / 2 - 0.06, d / 2 - 0.06, h + 0.002))
    return it


def sink(rng, width: float) -> Item:
    w, d = min(width, _u(rng, 0.45, 0.6)), _u(rng, 0.36, 0.44)
    basin = "metal" if rng.random() < 0.5 else "ceramic"
    it = Item("sink").add(basin, B(-w / 2, -d / 2, 0.0, w / 2, d / 2 - 0.08, _u(rng, 0.02, 0.15)))
    it.add("metal", cylinder((0, d / 2 - 0.04), 0.0, 0.25, 0.018, sections=10))
    it.add("metal", B(-0.012, d / 2 - 0.2, 0.22, 0.012, d / 2 - 0.03, 0.25))
    return it


def refrigerator(rng) -> Item:
    w, d, h = _u(rng, 0.6, 0.75), _u(rng, 0.62, 0.7), _u(rng, 1.75, 2.0)
    slot = "plastic_white" if rng.random() < 0.6 else "metal"
    it = Item("refrigerator").add(slot, B(-w / 2, -d / 2 + 0.04, 0.0, w / 2, d / 2, h))
    split = h * _u(rng, 0.3, 0.4)
    it.add(slot, B(-w / 2 + 0.003, -d / 2, 0.02, w / 2 - 0.003, -d / 2 + 0.04, split - 0.004))
    it.add(slot, B(-w / 2 + 0.003, -d / 2, split + 0.004, w / 2 - 0.003, -d / 2 + 0.04, h - 0.003))
    for z0, z1 in ((split - 0.3, split - 0.05), (split + 0.1, split + 0.6)):
        it.add("dark_metal", B(w / 2 - 0.07, -d / 2 - 0.035, z0, w / 2 - 0.05, -d / 2, z1))
    return it


def toilet(rng) -> Item:
    w = _u(rng, 0.36, 0.42)
    it = Item("toilet").add("ceramic", B(-0.12, -0.1, 0.0, 0.12, 0.2, 0.36))
    it.add("ceramic", cylinder((0, -0.1), 0.26, 0.4, w / 2, w / 2 * 1.05, sections=20, scale_y=1.35))
    it.add("white_paint", cylinder((0, -0.1), 0.4, 0.42, w / 2 * 1.02, sections=20, scale_y=1.35))
    it.add("ceramic", B(-w / 2 - 0.01, 0.18, 0.36, w / 2 + 0.01, 0.36, _u(rng, 0.72, 0.82)))
    return it


def bathtub(rng) -> Item:
    w, d, h = _u(rng, 1.5, 1.8), _u(rng, 0.7, 0.8), _u(rng, 0.5, 0.58)
    t = 0.07
    it = Item("bathtub").add("ceramic", B(-w / 2, -d / 2, 0.0, w / 2, d / 2, 0.12))
    it.add("ceramic", B(-w / 2, -d / 2, 0.12, w / 2, -d / 2 + t, h))
    it.add("ceramic", B(-w / 2, d / 2 - t, 0.12, w / 2, d / 2, h))
    it.add("ceramic", B(-w / 2, -d / 2 + t, 0.12, -w / 2 + t, d / 2 - t, h))
    it.add("ceramic", B(w / 2 - t, -d / 2 + t, 0.12, w / 2, d / 2 - t, h))
    it.add("metal", cylinder((w / 2 - t / 2, 0.0), h, h + 0.2, 0.015, sections=8))
    it.add("metal", B(w / 2 - 0.2, -0.012, h + 0.17, w / 2 - t / 2, 0.012, h + 0.2))
    return it


def monitor(rng, tv: bool = False, stand: bool = True) -> Item:
    """A computer monitor or a TV on a foot (``stand``) or for the wall."""
    w = _u(rng, 0.9, 1.45) if tv else _u(rng, 0.45, 0.65)
    h, t = w * _u(rng, 0.54, 0.6), 0.05 if tv else 0.025
    lift = (_u(rng, 0.05, 0.08) if tv else _u(rng, 0.1, 0.18)) if stand else 0.0
    it = Item("tv" if tv else "monitor")
    if stand:
        it.add("dark_metal", B(-0.12 if not tv else -w * 0.3, -0.08, 0.0, 0.12 if not tv else w * 0.3, 0.08, 0.012))
        it.add("dark_metal", B(-0.02, 0.0, 0.012, 0.02, 0.03, lift + 0.05))
    it.add("dark_metal", B(-w / 2, -t / 2, lift, w / 2, t / 2, lift + h))
    it.add("screen", B(-w / 2 + 0.012, -t / 2 - 0.002, lift + 0.012, w / 2 - 0.012, -t / 2, lift + h - 0.012))
    return it


def picture(rng, art_slot: str) -> Item:
    w, h = _u(rng, 0.3, 1.0), _u(rng, 0.3, 0.8)
    fw, fd = _u(rng, 0.02, 0.05), 0.03
    frame = str(rng.choice(["wood_dark", "wood_light", "white_paint", "dark_metal"]))
    it = Item("picture")
    it.add(frame, B(-w / 2, -fd / 2, 0.0, -w / 2 + fw, fd / 2, h))
    it.add(frame, B(w / 2 - fw, -fd / 2, 0.0, w / 2, fd / 2, h))
    it.add(frame, B(-w / 2 + fw, -fd / 2, 0.0, w / 2 - fw, fd / 2, fw))
    it.add(frame, B(-w / 2 + fw, -fd / 2, h - fw, w / 2 - fw, fd / 2, h))
    it.add(art_slot, B(-w / 2 + fw, -fd / 2 + 0.01, fw, w / 2 - fw, fd / 2, h - fw))
    return it


def rug(rng, w=None, d=None, slot="rug_a") -> Item:
    w = _u(rng, 1.2, 2.4) if w is None else w
    d = _u(rng, 0.8, 1.8) if d is None else d
    return Item("rug").add(slot, B(-w / 2, -d / 2, 0.0005, w / 2, d / 2, 0.009))


def plant(rng, small: bool = False) -> Item:
    r = _u(rng, 0.05, 0.09) if small else _u(rng, 0.11, 0.22)
    ph = r * _u(rng, 1.2, 2.2)
    it = Item("plant").add("pot", cylinder((0, 0), 0.0, ph, r * 0.85, r, sections=16))
    it.add("soil", cylinder((0, 0), ph, ph + 0.005, r * 0.92, sections=16))
    height = (_u(rng, 0.12, 0.35) if small else _u(rng, 0.3, 1.2))
    spread = r * (_u(rng, 1.2, 2.0))
    k = int(rng.integers(3, 7))
    for _ in range(k):
        cz = ph + _u(rng, 0.25, 1.0) * height
        rad = _u(rng, 0.5, 1.0) * spread
        ctr = (_u(rng, -0.4, 0.4) * spread, _u(rng, -0.4, 0.4) * spread, cz)
        it.add("leaves", ellipsoid(ctr, (rad, rad * _u(rng, 0.7, 1.0), min(rad * 1.2, height * 0.6)), subdivisions=2))
    it.add("leaves", cylinder((0, 0), ph, ph + height * 0.6, 0.012, sections=6))
    return it


def box_stack(rng) -> Item:
    it, z = Item("box"), 0.0
    w, d = _u(rng, 0.35, 0.65), _u(rng, 0.3, 0.55)
    for _ in range(int(rng.integers(1, 4))):
        h = _u(rng, 0.2, 0.45)
        ox, oy = _u(rng, -0.03, 0.03), _u(rng, -0.03, 0.03)
        it.add("cardboard", B(-w / 2 + ox, -d / 2 + oy, z, w / 2 + ox, d / 2 + oy, z + h))
        it.add("cardboard", B(-w / 2 + ox - 0.002, -0.03 + oy, z + h, w / 2 + ox + 0.002, 0.03 + oy, z + h + 0.002))
        z += h + 0.003
        w, d = w * _u(rng, 0.7, 1.0), d * _u(rng, 0.7, 1.0)
    return it


def clutter(rng) -> Item:
    """A small object for table tops and counters: vase, bowl, cups or a stack of books."""
    kind = int(rng.integers(4))
    if kind == 0:
        r, h = _u(rng, 0.04, 0.08), _u(rng, 0.15, 0.35)
        return Item("clutter").add(str(rng.choice(["ceramic", "pot", "paint"])), cylinder((0, 0), 0.0, h, r, r * _u(rng, 0.5, 1.2), sections=14))
    if kind == 1:
        r = _u(rng, 0.1, 0.16)
        return Item("clutter").add(str(rng.choice(["ceramic", "pot"])), cylinder((0, 0), 0.0, _u(rng, 0.05, 0.09), r * 0.6, r, sections=18))
    if kind == 2:
        it = Item("clutter")
        for k in range(int(rng.integers(1, 4))):
            it.add("ceramic", cylinder((k * 0.11, _u(rng, -0.02, 0.02)), 0.0, 0.095, 0.04, sections=12))
        return it
    it, z = Item("book"), 0.0
    for _ in range(int(rng.integers(1, 5))):
        w, d, h = _u(rng, 0.15, 0.3), _u(rng, 0.12, 0.22), _u(rng, 0.02, 0.05)
        ox = _u(rng, -0.02, 0.02)
        it.add("books", B(-w / 2 + ox, -d / 2, z, w / 2 + ox, d / 2, z + h))
        z += h + 0.001
    return it


def _rotx(mesh: Mesh, theta: float) -> Mesh:
    c, s = np.cos(theta), np.sin(theta)
    return transform(mesh, np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]), (0.0, 0.0, 0.0))


def pendant(rng, ceiling: float, bottom: float) -> Item:
    """A ceiling pendant: canopy, cord and shade with its bulb, hanging down to ``bottom`` (m)."""
    r, sh = _u(rng, 0.14, 0.24), _u(rng, 0.16, 0.28)
    top = ceiling - 0.002
    it = Item("lamp").add("dark_metal", cylinder((0, 0), top - 0.025, top, 0.06, sections=16))
    it.add("dark_metal", cylinder((0, 0), bottom + sh, top - 0.025, 0.005, sections=6))
    slot = "lampshade" if rng.random() < 0.5 else str(rng.choice(["metal", "dark_metal", "white_paint"]))
    it.add(slot, cylinder((0, 0), bottom, bottom + sh, r, r * _u(rng, 0.15, 0.4), sections=24))
    it.add("ceramic", ellipsoid((0, 0, bottom + sh * 0.35), (0.045, 0.045, 0.06), subdivisions=2))
    return it


def kitchen_item(rng) -> Item:
    """Worktop things: a kettle, storage jars, a cutting board or a fruit bowl."""
    kind = int(rng.integers(4))
    it = Item("clutter")
    if kind == 0:
        r = _u(rng, 0.07, 0.09)
        slot = str(rng.choice(["metal", "plastic_white", "dark_metal"]))
        it.add(slot, cylinder((0, 0), 0.0, 0.2, r, r * 0.8, sections=20))
        it.add(slot, cylinder((0, 0), 0.2, 0.22, r * 0.5, r * 0.45, sections=16))
        it.add("dark_metal", B(-0.012, r * 0.8, 0.05, 0.012, r * 0.8 + 0.06, 0.18))
        it.add(slot, cylinder((-r - 0.02, 0), 0.08, 0.16, 0.012, 0.01, sections=8))
    elif kind == 1:
        for k in range(int(rng.integers(2, 4))):
            h = _u(rng, 0.12, 0.22)
            it.add("ceramic", cylinder((k * 0.12, 0), 0.0, h, 0.05, sections=16))
            it.add("wood_light", cylinder((k * 0.12, 0), h, h + 0.025, 0.052, sections=16))
    elif kind == 2:
        w, d = _u(rng, 0.3, 0.45), _u(rng, 0.2, 0.3)
        it.add("wood_light", B(-w / 2, -d / 2, 0.0, w / 2, d / 2, 0.02, r=0.004))
    else:
        r = _u(rng, 0.12, 0.16)
        it.add("ceramic", cylinder((0, 0), 0.0, 0.08, r * 0.55, r, sections=24))
        for _ in range(int(rng.integers(3, 6))):
            a, q = _u(rng, 0, 2 * np.pi), _u(rng, 0.0, 0.5) * r
            fr = _u(rng, 0.03, 0.04)
            it.add(str(rng.choice(["leaves", "pot"])), ellipsoid((q * np.cos(a), q * np.sin(a), 0.08 + fr * 0.6), (fr, fr, fr)))
    return it


def bottles(rng) -> Item:
    """Toiletries: a few bottles with caps."""
    it = Item("clutter")
    for k in range(int(rng.integers(2, 5))):
        r, h = _u(rng, 0.025, 0.04), _u(rng, 0.1, 0.2)
        x = k * 0.09
        it.add(str(rng.choice(["plastic_white", "ceramic", "paint"])), cylinder((x, 0), 0.0, h, r, sections=14))
        it.add("dark_metal" if rng.random() < 0.5 else "metal", cylinder((x, 0), h, h + 0.03, r * 0.45, sections=10))
    return it


def basket(rng) -> Item:
    """A laundry or storage basket (a tapered tub with a rim)."""
    r, h = _u(rng, 0.17, 0.26), _u(rng, 0.25, 0.5)
    slot = str(rng.choice(["fabric_b", "cardboard", "wood_light"]))
    it = Item("box").add(slot, cylinder((0, 0), 0.0, h, r * 0.85, r, sections=24))
    it.add(slot, cylinder((0, 0), h, h + 0.02, r * 1.03, sections=24))
    return it


def pouf(rng) -> Item:
    """A footstool cushion on the floor (seating: class chair)."""
    w, h = _u(rng, 0.4, 0.6), _u(rng, 0.3, 0.42)
    return Item("chair").add("fabric_b", cushion(-w / 2, -w / 2, 0.0, w / 2, w / 2, h, sections=3))


def wall_clock(rng) -> Item:
    """A round clock for the wall (its face towards local -y), with hands."""
    r = _u(rng, 0.13, 0.2)
    it = Item("clutter").add(str(rng.choice(["dark_metal", "wood_dark", "white_paint"])),
                             _rotx(cylinder((0, 0), -0.02, 0.02, r, sections=32), np.pi / 2))
    it.add("plastic_white", _rotx(cylinder((0, 0), -0.026, -0.02, r * 0.9, sections=32), np.pi / 2))
    it.add("dark_metal", B(-0.004, -0.032, -0.004, 0.004, -0.026, r * 0.7, r=0.001))
    it.add("dark_metal", B(-0.004, -0.032, -0.004, r * 0.5, -0.026, 0.004, r=0.001))
    return it


def coat_hooks(rng) -> Item:
    """A wall board with hooks (its front towards local -y)."""
    w = _u(rng, 0.5, 1.0)
    slot = _wood(rng) if rng.random() < 0.7 else "white_paint"
    it = Item("clutter").add(slot, B(-w / 2, -0.022, 0.0, w / 2, 0.0, 0.1, r=0.004))
    n = int(rng.integers(3, 6))
    for x in np.linspace(-w / 2 + 0.08, w / 2 - 0.08, n):
        it.add("metal", B(x - 0.008, -0.07, 0.04, x + 0.008, -0.022, 0.056, r=0.003))
        it.add("metal", B(x - 0.008, -0.07, 0.056, x + 0.008, -0.055, 0.09, r=0.003))
    return it


def laptop(rng) -> Item:
    """An open laptop: base and a screen lid leaning back."""
    w, d = _u(rng, 0.3, 0.36), _u(rng, 0.21, 0.25)
    it = Item("clutter").add("dark_metal", B(-w / 2, -d / 2, 0.0, w / 2, d / 2, 0.018, r=0.004))
    lid = concat([B(-w / 2, -0.004, 0.0, w / 2, 0.004, d, r=0.002)])
    scr = B(-w / 2 + 0.015, -0.006, 0.015, w / 2 - 0.015, -0.004, d - 0.015, r=0.0)
    tilt = -0.3
    for slot, m in (("dark_metal", lid), ("screen", scr)):
        it.add(slot, transform(_rotx(m, tilt), np.eye(3), (0.0, d / 2 - 0.01, 0.018)))
    return it


def table_lamp(rng) -> Item:
    r, ph = _u(rng, 0.1, 0.17), _u(rng, 0.22, 0.38)
    base = str(rng.choice(["metal", "ceramic", "dark_metal"]))
    it = Item("lamp").add(base, cylinder((0, 0), 0.0, 0.025, _u(rng, 0.06, 0.09), sections=14))
    it.add(base, cylinder((0, 0), 0.025, ph, 0.012, sections=8))
    it.add("lampshade", cylinder((0, 0), ph, ph + _u(rng, 0.16, 0.24), r, r * _u(rng, 0.6, 0.9), sections=18))
    return it


def floor_lamp(rng) -> Item:
    r, ph = _u(rng, 0.16, 0.25), _u(rng, 1.3, 1.6)
    it = Item("lamp").add("dark_metal", cylinder((0, 0), 0.0, 0.03, _u(rng, 0.13, 0.18), sections=16))
    it.add("metal", cylinder((0, 0), 0.03, ph, 0.013, sections=8))
    it.add("lampshade", cylinder((0, 0), ph, ph + _u(rng, 0.22, 0.32), r, r * _u(rng, 0.6, 0.85), sections=20))
    return it


# ----------------------------------------------------------------------------- placement

def _theta_facing(n_in: np.ndarray) -> float:
    """Rotation that turns local +y (an item's back) to ``-n_in`` (towards the wall)."""
    return float(np.arctan2(n_in[0], -n_in[1]))


class RoomFurnisher:
    """Places items in one room; collects the SceneObjects it creates."""

    def __init__(self, plan: Plan, room: Room, lib: MaterialLibrary, rng: np.random.Generator,
                 next_instance: int, density: float, clutter_level: float, max_objects: int,
                 fixtures: list[Polygon] = ()):
        self.plan, self.room, self.lib, self.rng = plan, room, lib, rng
        self.instance = next_instance
        self.density, self.clutter_level, self.max_objects = density, clutter_level, max_objects
        self.inner = Polygon(room.interior)
        self.safe = self.inner.buffer(-0.004, join_style="mitre")
        self.objects: list[SceneObject] = []
        self.placed: list[Placed] = []
        self.n_items = 0
        self.occ: list[tuple] = []  # (footprint, z0, z1, soft (a route), footprint bounds)
        self.rugs: list[tuple[Polygon, float]] = []
        self.walls = self._wall_segments()
        self._keepouts(fixtures)

    # -- geometry of the room
    def _wall_segments(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
        c = np.asarray(self.room.interior + [self.room.interior[0]])
        segs = []
        for p, q in zip(c[:-1], c[1:], strict=True):
            L = float(np.linalg.norm(q - p))
            if L > 0.3:
                e = (q - p) / L
                segs.append((p, e, np.array([-e[1], e[0]]), L))
        return segs

    def _keepouts(self, fixtures) -> None:
        """Door approaches, window reveals and ceiling fixtures (the routes to the centre come later)."""
        t = self.plan.wall_thickness
        self.door_fronts: list[np.ndarray] = []
        for d in self.plan.doors:
            if self.room.index not in d.rooms:
                continue
            n = np.array([0.0, 1.0]) if d.axis == 0 else np.array([1.0, 0.0])
            c = np.asarray(d.center)
            if not self.inner.contains(Point(c + n * (t / 2 + 0.1))):
                n = -n
            a = np.array([1.0, 0.0]) if d.axis == 0 else np.array([0.0, 1.0])
            hw = d.width / 2 + 0.14  # the casing and a hand's width
            face = c + n * (t / 2 - 0.01)
            zone = Polygon([face - a * hw, face + a * hw, face + a * hw + n * 1.2, face - a * hw + n * 1.2])
            self._occupy(zone, 0.01 if d.rooms[1] >= 0 else 0.02, 2.4, False)  # rugs (< 1 cm) may pass
            self.door_fronts.append(c + n * (t / 2 + 0.6))
        for w in self.plan.windows:
            if w.room != self.room.index:
                continue
            a = np.array([1.0, 0.0]) if w.axis == 0 else np.array([0.0, 1.0])
            n = -np.asarray(w.normal)
            face = np.asarray(w.center) + n * (t / 2 - 0.01)
            hw = w.width / 2 + 0.1
            zone = Polygon([face - a * hw, face + a * hw, face + a * hw + n * 0.14, face - a * hw + n * 0.14])
            self._occupy(zone, w.sill - 0.07, w.top + 0.1, False)
        for fp in fixtures:
            self._occupy(fp, self.room.ceiling_height - 0.05, self.room.ceiling_height + 0.1, False)

    def open_routes(self, res: float = 0.05) -> bool:
        """Fix the room's free centre and reserve a corridor from every door to it.

        On a ``res`` grid, the walkable cells keep 0.4 m from the walls and half the
        corridor width from every obstacle placed so far (rugs excepted); the centre is
        the walkable cell farthest from everything, and each door front is joined to it by
        a minimum-cost path, buffered to :data:`CORRIDOR_WIDTH` and kept clear from then on.

        Returns:
            False (reserving nothing) if some door cannot reach the centre.
        """
        from scipy.ndimage import distance_transform_edt
        from skimage.graph import MCP_Geometric

        x0, y0, x1, y1 = self.inner.bounds
        xs, ys = np.arange(x0 + res / 2, x1, res), np.arange(y0 + res / 2, y1, res)
        X, Y = np.meshgrid(xs, ys)
        inside = shapely.contains_xy(self.inner, X, Y)
        obstacles = [p.footprint for p in self.placed if p.z0 < 2.0 and p.z1 > 0.02]
        blocked = np.zeros_like(inside)
        if obstacles:
            grown = shapely.unary_union(obstacles).buffer(CORRIDOR_WIDTH / 2 + GAP, join_style="mitre")
            blocked = shapely.contains_xy(grown, X, Y)
        walk = inside & shapely.contains_xy(self.inner.buffer(-0.4, join_style="mitre"), X, Y) & ~blocked
        if not walk.any():
            return False
        clear = distance_transform_edt(inside & ~blocked)
        clear[~walk] = -1
        ci = np.unravel_index(int(np.argmax(clear)), clear.shape)
        centre = np.array([xs[ci[1]], ys[ci[0]]])
        mcp = MCP_Geometric(np.where(walk, 1.0, np.inf))
        mcp.find_costs([ci])
        routes = []
        for front in self.door_fronts:
            j = (int(np.clip(round((front[1] - ys[0]) / res), 0, len(ys) - 1)),
                 int(np.clip(round((front[0] - xs[0]) / res), 0, len(xs) - 1)))
            if not walk[j]:
                near = np.argwhere(walk)
                dist = np.hypot(near[:, 0] - j[0], near[:, 1] - j[1])
                if dist.min() * res > 0.35:
                    return False
                j = tuple(near[int(np.argmin(dist))])
            path = np.array(mcp.traceback(j)) if np.isfinite(mcp.find_costs([ci], [j])[0][j]) else None
            if path is None:
                return False
            pts = np.column_stack([xs[path[:, 1]], ys[path[:, 0]]])
            line = LineString(np.vstack([front, pts])) if len(pts) > 1 else LineString([front, centre])
            routes.append(line.simplify(0.02).buffer(CORRIDOR_WIDTH / 2))
        self._occupy(Point(centre).buffer(CENTRE_RADIUS), 0.02, 2.4, True)
        for r in routes:
            self._occupy(r, 0.02, 2.4, True)
        self.room.centre = (float(centre[0]), float(centre[1]))
        return True

    def checkpoint(self) -> tuple:
        return len(self.occ), len(self.rugs), len(self.placed), len(self.objects), self.n_items, self.instance

    def rollback(self, cp: tuple) -> None:
        """Undo every placement made since ``cp``."""
        no, nr, npl, nob, self.n_items, self.instance = cp
        del self.occ[no:], self.rugs[nr:], self.placed[npl:], self.objects[nob:]

    # -- validity and commit
    def _occupy(self, poly: Polygon, z0: float, z1: float, soft: bool) -> None:
        self.occ.append((poly, z0, z1, soft, poly.bounds))

    def _fits(self, fp: Polygon, z0: float, z1: float, inside: Placed | None = None, flat: bool = False) -> bool:
        """Free floor and no overlap; ``flat`` (wall-hung, a few cm proud) items may enter the routes.

        Footprints are axis-aligned boxes, so growing one by GAP is growing its bounds."""
        if not self.safe.contains(fp):
            return False
        x0, y0, x1, y1 = fp.bounds
        x0, y0, x1, y1 = x0 - GAP, y0 - GAP, x1 + GAP, y1 + GAP
        grown = None
        skip = None if inside is None else inside.footprint
        for poly, a, b, soft, (bx0, by0, bx1, by1) in self.occ:
            if a >= z1 or z0 >= b or poly is skip or (soft and flat) or bx0 > x1 or bx1 < x0 or by0 > y1 or by1 < y0:
                continue
            grown = box2(x0, y0, x1, y1) if grown is None else grown
            if grown.intersects(poly):
                return False
        return True

    def _pose(self, item: Item, R: np.ndarray, origin: np.ndarray):
        lo, hi = item.bounds()
        corners = np.array([[x, y, 0.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]) @ R.T + origin
        fp = box2(*corners[:, :2].min(0), *corners[:, :2].max(0))
        return fp, origin[2] + lo[2], origin[2] + hi[2]

    def try_place(self, item: Item, R: np.ndarray, origin: np.ndarray, on_floor: bool = True,
                  inside: Placed | None = None, flat: bool = False) -> Placed | None:
        """Place ``item`` at pose (R, origin) if it fits; floor items are lifted onto rugs.

        ``inside``: a placed item that this one nests in by construction (books in
        their bookshelf), exempt from the footprint test.
        """
        if self.n_items >= self.max_objects:
            return None
        origin = np.asarray(origin, dtype=np.float64).copy()
        fp, z0, z1 = self._pose(item, R, origin)
        if on_floor and item.cls != "rug":
            lift = max((top for poly, top in self.rugs if poly.intersects(fp)), default=0.0)
            origin[2] += lift
            z0, z1 = z0 + lift, z1 + lift
        if not self._fits(fp, z0, z1, inside, flat):
            return None
        p = Placed(item, R, origin, fp, z0, z1)
        self._occupy(fp, z0, z1, False)
        if item.cls == "rug":
            self.rugs.append((fp, z1 + 0.0005))
        self.placed.append(p)
        self.n_items += 1
        self._emit(p)
        return p

    def _emit(self, p: Placed) -> None:
        inst = self.instance
        self.instance += 1
        for slot, meshes in p.item.parts.items():
            mesh = transform(concat(meshes), p.R, p.origin)
            mat = self.lib.get(slot)
            self.objects.append(make_object(f"{p.item.cls}#{inst}/{slot}", CLASS_ID[p.item.cls], inst, mesh,
                                            mat, self.lib.materials[mat].texture_size_m))

    # -- placement strategies
    def _wall_pose(self, item: Item, seg, s: float, gap: float, z: float):
        p, e, n, _ = seg
        R = rotz(_theta_facing(n))
        lo, hi = item.bounds()
        cx = (lo[0] + hi[0]) / 2
        xdir = R[:2, 0]
        origin2 = p + e * s + n * (gap + hi[1]) - xdir * cx
        return R, np.array([origin2[0], origin2[1], z])

    def on_wall(self, item: Item, tries: int = 30, gap: float = 0.015, z: float = 0.0,
                segs=None, corner: bool = False, on_floor: bool = True, then=None, flat: bool = False) -> Placed | None:
        """Back against a wall, at a random position along a random wall (longer walls likelier).

        ``then(placed) -> bool`` places dependent items (a TV on its stand); if it returns
        False the whole group is undone and the next position tried.
        """
        segs = self.walls if segs is None else segs
        if not segs:
            return None
        lo, hi = item.bounds()
        width = hi[0] - lo[0]
        lengths = np.array([s[3] for s in segs])
        for _ in range(tries):
            seg = segs[int(self.rng.choice(len(segs), p=lengths / lengths.sum()))]
            L = seg[3]
            if L < width + 0.02:
                continue
            if corner and self.rng.random() < 0.7:
                s = width / 2 + 0.01 if self.rng.random() < 0.5 else L - width / 2 - 0.01
            else:
                s = self.rng.uniform(width / 2 + 0.01, L - width / 2 - 0.01)
            R, origin = self._wall_pose(item, seg, s, gap, z)
            cp = self.checkpoint()
            placed = self.try_place(item, R, origin, on_floor=on_floor, flat=flat)
            if placed is not None:
                if then is None or then(placed):
                    return placed
                self.rollback(cp)
        return None

    def free(self, item: Item, tries: int = 30, then=None) -> Placed | None:
        """Anywhere on the free floor, rotated by a random quarter turn (``then`` as in :meth:`on_wall`)."""
        x0, y0, x1, y1 = self.inner.bounds
        for _ in range(tries):
            R = rotz(np.pi / 2 * int(self.rng.integers(4)))
            origin = np.array([self.rng.uniform(x0, x1), self.rng.uniform(y0, y1), 0.0])
            cp = self.checkpoint()
            placed = self.try_place(item, R, origin)
            if placed is not None:
                if then is None or then(placed):
                    return placed
                self.rollback(cp)
        return None

    def on_top(self, item: Item, support: Placed, tries: int = 12, where: str = "any") -> Placed | None:
        """On the top surface of ``support``, same orientation, within its footprint."""
        lo, hi = item.bounds()
        slo, shi = support.item.bounds()
        mx, my = (hi[0] - lo[0]) / 2 + 0.01, (hi[1] - lo[1]) / 2 + 0.01
        if shi[0] - slo[0] < 2 * mx or shi[1] - slo[1] < 2 * my:
            return None
        for _ in range(tries):
            lx = 0.0 if where == "centre" else self.rng.uniform(slo[0] + mx, shi[0] - mx)
            ly = (shi[1] - my) if where == "back" else self.rng.uniform(slo[1] + my, shi[1] - my)
            local = np.array([lx - (lo[0] + hi[0]) / 2, ly - (lo[1] + hi[1]) / 2, shi[2] + 0.001 - lo[2]])
            placed = self.try_place(item, support.R, support.R @ local + support.origin, on_floor=False)
            if placed is not None:
                return placed
        return None

    def beside(self, item: Item, anchor: Placed, side: int, gap: float = 0.05) -> Placed | None:
        """Against the same wall as ``anchor``, immediately to its left (-1) or right (+1)."""
        alo, ahi = anchor.item.bounds()
        lo, hi = item.bounds()
        xdir = anchor.R[:2, 0]
        back = anchor.R @ np.array([(alo[0] + ahi[0]) / 2, ahi[1], 0.0]) + anchor.origin
        off = side * ((ahi[0] - alo[0]) / 2 + gap + (hi[0] - lo[0]) / 2)
        centre_back = back[:2] + xdir * off
        local_back = np.array([(lo[0] + hi[0]) / 2, hi[1]])
        origin2 = centre_back - anchor.R[:2, :2] @ local_back
        return self.try_place(item, anchor.R, np.array([origin2[0], origin2[1], 0.0]))

    def in_front(self, item: Item, anchor: Placed, dist: float, face_anchor: bool = False) -> Placed | None:
        """``dist`` metres in front of ``anchor`` (along its local -y), centred on it."""
        alo, ahi = anchor.item.bounds()
        lo, hi = item.bounds()
        R = anchor.R @ rotz(np.pi) if face_anchor else anchor.R
        front = anchor.R @ np.array([(alo[0] + ahi[0]) / 2, alo[1], 0.0]) + anchor.origin
        fwd = -anchor.R[:, 1]
        half = (hi[1] - lo[1]) / 2
        centre = front + fwd * (dist + half)
        local_c = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
        origin = centre - R @ local_c
        origin[2] = 0.0
        return self.try_place(item, R, origin)

    def chance(self, p: float) -> bool:
        return self.rng.random() < min(1.0, p * self.density)


# ----------------------------------------------------------------------------- room programs
# Each room type has an anchor (the piece the room is arranged around: bed, sofa, kitchen
# run...), placed before the free centre and the door corridors are fixed, and the rest.


def _wood(rng) -> str:
    return "wood_light" if rng.random() < 0.55 else "wood_dark"


def _segments_facing(f: RoomFurnisher, n: np.ndarray):
    return [s for s in f.walls if np.dot(s[2], n) > 0.9]


def _pictures(f: RoomFurnisher, count: int, prefer=None) -> None:
    for k in range(count):
        it = picture(f.rng, f"painting_{int(f.rng.integers(3))}")
        lo, hi = it.bounds()
        z = float(f.rng.uniform(1.45, 1.7)) - (hi[2] - lo[2]) / 2
        segs = prefer if prefer and k == 0 else None
        f.on_wall(it, tries=20, gap=0.006, z=z, segs=segs, on_floor=False, flat=True)


def _clutter_on(f: RoomFurnisher, support: Placed | None, count: int) -> None:
    if support is None:
        return
    for _ in range(count):
        item = plant(f.rng, small=True) if f.rng.random() < 0.25 else clutter(f.rng)
        f.on_top(item, support)


def _kitchen_clutter_on(f: RoomFurnisher, support: Placed | None, count: int) -> None:
    if support is None:
        return
    for _ in range(count):
        f.on_top(kitchen_item(f.rng) if f.rng.random() < 0.75 else clutter(f.rng), support)


def _floor_things(f: RoomFurnisher, count: int, kinds=("basket", "box", "pouf", "plant")) -> None:
    """Small things on the floor: baskets and boxes by the walls, poufs in the open, plants in corners."""
    for _ in range(count):
        kind = kinds[int(f.rng.integers(len(kinds)))]
        if kind == "basket":
            f.on_wall(basket(f.rng), corner=f.rng.random() < 0.5, gap=0.03, tries=12)
        elif kind == "box":
            f.on_wall(box_stack(f.rng), corner=True, tries=12)
        elif kind == "pouf":
            f.free(pouf(f.rng), tries=12)
        else:
            f.on_wall(plant(f.rng), corner=True, gap=0.05, tries=12)


def _clock(f: RoomFurnisher) -> None:
    it = wall_clock(f.rng)
    f.on_wall(it, tries=15, gap=0.006, z=float(f.rng.uniform(1.8, 2.05)), on_floor=False, flat=True)


def _pendant_over(f: RoomFurnisher, t: Placed | None) -> None:
    """A pendant lamp centred over a (dining) table."""
    if t is None:
        return
    lo, hi = t.item.bounds()
    centre = t.origin + t.R @ np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    bottom = t.z1 + float(f.rng.uniform(0.6, 0.8))
    if f.room.ceiling_height - bottom < 0.45:
        return
    f.try_place(pendant(f.rng, f.room.ceiling_height, bottom), np.eye(3), np.array([centre[0], centre[1], 0.0]),
                on_floor=False)


def _shelf(f: RoomFurnisher, slot: str) -> None:
    shelf, books = bookshelf(f.rng, slot)
    f.on_wall(shelf, then=lambda p: not books.parts or f.try_place(books, p.R, p.origin, on_floor=False, inside=p) is not None)


def _turned(item: Item) -> Item:
    """The item turned a quarter (its long side becomes its back), for beds along a wall."""
    R = rotz(-np.pi / 2)
    return Item(item.cls, {k: [transform(m, R, (0.0, 0.0, 0.0)) for m in ms] for k, ms in item.parts.items()})


def _bed_group(f: RoomFurnisher, ctx: dict) -> None:
    """Bed with its head against a wall (else its side), nightstands and lamps beside it."""
    rng = f.rng
    slot = _wood(rng) if rng.random() < 0.7 else "fabric_b"
    b = None
    for variant in ("head", "head", "side", "side")[min(ctx.get("attempt", 0), 2):]:
        it = bed(rng, slot)
        if variant == "side":
            it = _turned(it)
        b = f.on_wall(it, tries=25, gap=0.01)
        if b is not None:
            break
    if b is None:
        return
    ctx["bed"] = b
    slot = _wood(rng)
    for side in ((-1, 1) if variant == "head" else (int(rng.choice([-1, 1])),)):
        if f.chance(0.9):
            ns = f.beside(nightstand(rng, slot), b, side)
            if ns is not None and f.chance(0.8):
                f.on_top(table_lamp(rng), ns, where="centre")
                _clutter_on(f, ns, int(rng.random() < 0.3 * f.clutter_level))


def _desk_group(f: RoomFurnisher, monitors: int) -> None:
    rng = f.rng
    chair_item = office_chair(rng, "fabric_c") if rng.random() < 0.6 else chair(rng, _wood(rng), "fabric_c")
    d = f.on_wall(desk(rng, _wood(rng)), tries=40,
                  then=lambda p: f.in_front(chair_item, p, 0.06, face_anchor=True) is not None)
    if d is None:
        return
    for _ in range(monitors):
        f.on_top(monitor(rng), d, where="back")
    if f.chance(0.5):
        f.on_top(table_lamp(rng), d)
    if monitors == 0 or f.chance(0.3):
        f.on_top(laptop(rng), d)
    _clutter_on(f, d, int(rng.integers(0, 3) * f.clutter_level))


def _chairs_around(f: RoomFurnisher, t: Placed, min_chairs: int) -> bool:
    rng = f.rng
    lo, hi = t.item.bounds()
    centre = t.origin + t.R @ np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    proto = chair(rng, _wood(rng), "fabric_c" if rng.random() < 0.5 else _wood(rng))
    clo, chi = proto.bounds()
    cd = (chi[1] - clo[1]) / 2
    placed = 0
    for axis, half in ((1, (hi[1] - lo[1]) / 2), (0, (hi[0] - lo[0]) / 2)):
        other = (hi[0] - lo[0]) if axis == 1 else (hi[1] - lo[1])
        for sgn in (-1, 1):
            for off in ([0.0] if other < 1.2 else [-other / 4, other / 4]):
                local_dir, perp = np.zeros(3), np.zeros(3)
                local_dir[axis], perp[1 - axis] = sgn, 1.0
                d = t.R @ local_dir
                pos = centre + d * (half + 0.04 + cd) + (t.R @ perp) * off
                R = rotz(np.arctan2(-d[0], d[1]))
                origin = pos - R @ np.array([(clo[0] + chi[0]) / 2, (clo[1] + chi[1]) / 2, 0.0])
                origin[2] = 0.0
                placed += f.try_place(proto, R, origin) is not None
    return placed >= min_chairs


def _dining_group(f: RoomFurnisher) -> None:
    t = f.free(table(f.rng, "dining", _wood(f.rng)), tries=40, then=lambda p: _chairs_around(f, p, 2))
    if f.chance(0.7):
        _pendant_over(f, t)
    _kitchen_clutter_on(f, t, int(f.rng.integers(1, 3) * f.clutter_level))


def _kitchen_run(f: RoomFurnisher, segs=None, max_modules: int = 6) -> Placed | None:
    rng = f.rng
    segs = sorted(f.walls if segs is None else segs, key=lambda s: -s[3])
    for seg in segs[:3]:
        for modules in range(min(max_modules, int((seg[3] - 0.05) / 0.6)), 1, -1):
            it = counter(rng, modules * 0.6, with_cooktop=True)
            c = f.on_wall(it, tries=8, segs=[seg], gap=0.005)
            if c is None:
                continue
            _, hi = it.bounds()
            sk = sink(rng, 0.5)
            slo, shi = sk.bounds()
            for k in rng.permutation(modules - 1):  # any module but the cooktop's (the last)
                xc = -modules * 0.3 + 0.3 + 0.6 * k
                local = np.array([xc - (slo[0] + shi[0]) / 2, 0.28 - shi[1], hi[2] + 0.001 - slo[2]])
                if f.try_place(sk, c.R, c.R @ local + c.origin, on_floor=False) is not None:
                    break
            if f.chance(0.8) and f.room.ceiling_height > 2.3:
                base = 1.45
                ub = cabinet_box(rng, modules * 0.6, 0.34, min(0.75, f.room.ceiling_height - base - 0.1),
                                 "paint", legs=False, base=base)
                f.try_place(ub, c.R, c.origin + c.R @ np.array([0.0, 0.3 - 0.17, 0.0]), on_floor=False)
            _kitchen_clutter_on(f, c, int(rng.integers(2, 6) * f.clutter_level))
            return c
    return None


def _kitchen_anchor(f: RoomFurnisher, ctx: dict) -> None:
    run = _kitchen_run(f, max_modules=6 - ctx.get("attempt", 0) // 2)
    if run is not None and ctx.get("attempt", 0) < 2 and f.chance(0.35):
        n = -run.R[:2, 1]
        _kitchen_run(f, [s for s in f.walls if abs(np.dot(s[2], n)) < 0.1])
    if f.chance(0.9):
        f.on_wall(refrigerator(f.rng), corner=True)


def _kitchen_rest(f: RoomFurnisher, ctx: dict) -> None:
    if f.chance(0.75):
        _dining_group(f)
    if f.chance(0.3):
        f.on_wall(plant(f.rng), corner=True, gap=0.05)
    if f.chance(0.4):
        _clock(f)
    _floor_things(f, int(f.rng.integers(0, 2) * f.clutter_level), kinds=("basket", "box", "plant"))
    _pictures(f, int(f.rng.random() < 0.4) + int(f.room.area > 14))


def _living_anchor(f: RoomFurnisher, ctx: dict) -> None:
    """Sofa with a coffee table (and often a rug) in front; smaller variants if that does not fit."""
    rng = f.rng
    want_rug = f.chance(0.7)

    def front_group(s: Placed) -> bool:
        if want_rug:
            slo, shi = s.item.bounds()
            f.in_front(rug(rng, w=(shi[0] - slo[0]) * rng.uniform(0.8, 1.1), d=rng.uniform(1.2, 1.8)), s, 0.06)
        ctx["coffee"] = f.in_front(table(rng, "coffee", _wood(rng)), s, rng.uniform(0.35, 0.5))
        return ctx["coffee"] is not None

    variants = ((int(rng.integers(2, 4)), False, front_group), (2, False, front_group), (2, True, front_group),
                (2, True, None))
    for seats, compact, then in variants[min(ctx.get("attempt", 0) // 2, 2):]:
        ctx["sofa"] = f.on_wall(sofa(rng, seats, "fabric_a", compact=compact), tries=25, then=then)
        if ctx["sofa"] is not None:
            break
    if ctx["alone"]:
        _bed_group(f, ctx)


def _living_rest(f: RoomFurnisher, ctx: dict) -> None:
    rng = f.rng
    s = ctx.get("sofa")
    if s is not None:
        _clutter_on(f, ctx.get("coffee"), int(rng.integers(1, 4) * f.clutter_level))
        if f.chance(0.4):
            f.beside(table(rng, "side", _wood(rng)), s, int(rng.choice([-1, 1])))
        _pictures(f, 1, prefer=_segments_facing(f, -s.R[:2, 1]))
    if f.chance(0.85):
        tv = monitor(rng, tv=True)

        def put_tv(p: Placed) -> bool:
            return f.on_top(tv, p, where="centre") is not None

        segs = (_segments_facing(f, s.R[:2, 1]) or None) if s is not None else None
        stand = cabinet(rng, "tv", _wood(rng))
        if f.on_wall(stand, segs=segs, tries=30, then=put_tv) is None and f.on_wall(stand, then=put_tv) is None:
            wall_tv = monitor(rng, tv=True, stand=False)
            z = float(rng.uniform(0.9, 1.1))
            if f.on_wall(wall_tv, segs=segs, z=z, gap=0.02, on_floor=False) is None:
                f.on_wall(wall_tv, z=z, gap=0.02, on_floor=False)
    for _ in range(int(rng.integers(0, 3))):
        if f.chance(0.45):
            f.free(sofa(rng, 1, "fabric_b", cls="chair"))
    if f.chance(0.6):
        _shelf(f, _wood(rng))
    if f.chance(0.5):
        _clutter_on(f, f.on_wall(cabinet(rng, "sideboard", _wood(rng))), int(rng.integers(1, 4) * f.clutter_level))
    if f.chance(0.6):
        f.on_wall(floor_lamp(rng), corner=True, gap=0.1)
    for _ in range(int(rng.integers(1, 3))):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    _pictures(f, int(rng.integers(0, 3)))
    if ctx["alone"]:
        _kitchen_anchor(f, ctx)
        if f.chance(0.6):
            _dining_group(f)
    elif f.chance(0.25):
        _dining_group(f)
    if f.chance(0.2):
        _desk_group(f, monitors=1)
    if f.chance(0.15):
        f.on_wall(box_stack(rng), corner=True)
    if f.chance(0.3):
        _clock(f)
    _floor_things(f, int(rng.integers(1, 4) * f.clutter_level))


def _bedroom_rest(f: RoomFurnisher, ctx: dict) -> None:
    rng = f.rng
    b = ctx.get("bed")
    if b is not None:
        if f.chance(0.5):
            f.in_front(rug(rng, slot="rug_b"), b, 0.1)
        _pictures(f, 1, prefer=_segments_facing(f, -b.R[:2, 1]))
    if f.chance(0.9):
        f.on_wall(wardrobe(rng, _wood(rng)), corner=True, tries=40)
    if f.chance(0.45):
        _desk_group(f, monitors=int(rng.random() < 0.5))
    if f.chance(0.5):
        _clutter_on(f, f.on_wall(cabinet(rng, "dresser", _wood(rng))), int(rng.integers(0, 3) * f.clutter_level))
    if f.chance(0.3):
        _shelf(f, _wood(rng))
    if f.chance(0.5):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    if f.chance(0.2):
        f.free(sofa(rng, 1, "fabric_b", cls="chair"))
    if f.chance(0.3):
        f.on_wall(box_stack(rng), corner=True)
    if f.chance(0.2):
        _clock(f)
    _floor_things(f, int(rng.integers(1, 3) * f.clutter_level), kinds=("basket", "box", "pouf", "plant"))
    _pictures(f, int(rng.integers(0, 2)) + int(f.room.area > 13))


def _bathroom_anchor(f: RoomFurnisher, ctx: dict) -> None:
    if f.chance(0.7):
        f.on_wall(bathtub(f.rng), corner=True, gap=0.005, tries=40)


def _bathroom_rest(f: RoomFurnisher, ctx: dict) -> None:
    rng = f.rng
    f.on_wall(toilet(rng), tries=40, gap=0.02)
    sk = sink(rng, 0.6)
    vanity = f.on_wall(cabinet(rng, "vanity", "white_paint" if rng.random() < 0.5 else _wood(rng)), tries=40,
                       then=lambda p: f.on_top(sk, p, where="back") is not None)
    for _ in range(int(rng.integers(1, 3) * f.clutter_level)):
        if vanity is not None:
            f.on_top(bottles(rng), vanity)
    if f.chance(0.6):
        f.on_wall(basket(rng), corner=True, gap=0.03, tries=15)
    if f.chance(0.5):
        _pictures(f, 1)
    if f.chance(0.3):
        f.on_wall(cabinet(rng, "tall", "white_paint"), corner=True)
    if f.chance(0.6):
        f.free(rug(rng, w=rng.uniform(0.5, 0.9), d=rng.uniform(0.4, 0.6), slot="rug_b"))
    if f.chance(0.25):
        f.on_wall(plant(rng), corner=True)


def _office_anchor(f: RoomFurnisher, ctx: dict) -> None:
    _desk_group(f, monitors=int(f.rng.integers(1, 3)))


def _office_rest(f: RoomFurnisher, ctx: dict) -> None:
    rng = f.rng
    for _ in range(int(rng.integers(1, 3))):
        _shelf(f, _wood(rng))
    if f.chance(0.6):
        _clutter_on(f, f.on_wall(cabinet(rng, "filing", _wood(rng))), int(rng.integers(0, 2) * f.clutter_level))
    if f.chance(0.7):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    if f.chance(0.5):
        f.on_wall(box_stack(rng), corner=True)
    if f.chance(0.3):
        f.free(sofa(rng, 1, "fabric_b", cls="chair"))
    if f.chance(0.4):
        f.free(rug(rng))
    if f.chance(0.3):
        f.on_wall(floor_lamp(rng), corner=True, gap=0.1)
    if f.chance(0.4):
        _clock(f)
    _floor_things(f, int(rng.integers(0, 3) * f.clutter_level), kinds=("basket", "box", "plant"))
    _pictures(f, int(rng.integers(1, 3)))


def _corridor_rest(f: RoomFurnisher, ctx: dict) -> None:
    rng = f.rng
    if f.chance(0.6):
        _clutter_on(f, f.on_wall(cabinet(rng, "shoe", _wood(rng))), int(rng.integers(0, 3) * f.clutter_level))
    if f.chance(0.5):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    if f.chance(0.8):
        x0, y0, x1, y1 = f.inner.bounds
        L, W = max(x1 - x0, y1 - y0), min(x1 - x0, y1 - y0)
        f.free(rug(rng, w=min(L - 0.6, rng.uniform(1.5, 3.5)), d=min(W - 0.3, rng.uniform(0.6, 0.9)), slot="rug_b"),
               tries=40)
    if f.chance(0.2):
        f.on_wall(box_stack(rng), corner=True)
    if f.chance(0.4):
        _clock(f)
    if f.chance(0.8):
        f.on_wall(coat_hooks(rng), tries=20, gap=0.006, z=float(rng.uniform(1.6, 1.75)), on_floor=False, flat=True)
    _floor_things(f, int(rng.integers(0, 2) * f.clutter_level), kinds=("basket", "plant"))
    _pictures(f, int(rng.integers(2, 5)) + int(f.room.area > 10))


def _nothing(f: RoomFurnisher, ctx: dict) -> None:
    return None


PROGRAMS = {
    "living_room": (_living_anchor, _living_rest),
    "bedroom": (_bed_group, _bedroom_rest),
    "kitchen": (_kitchen_anchor, _kitchen_rest),
    "bathroom": (_bathroom_anchor, _bathroom_rest),
    "office": (_office_anchor, _office_rest),
    "corridor": (_nothing, _corridor_rest),
}


def furnish_room(f: RoomFurnisher, n_rooms: int, anchor_tries: int = 6) -> None:
    """Run the room type's program: the anchor until the doors can still reach a free
    centre (else without it), then the corridors are reserved, then the rest."""
    anchor, rest = PROGRAMS[f.room.type]
    ctx: dict = {"alone": n_rooms == 1}
    for attempt in range(anchor_tries):  # later attempts try smaller variants
        ctx = {"alone": n_rooms == 1, "attempt": attempt}
        cp = f.checkpoint()
        anchor(f, ctx)
        if f.open_routes():
            break
        f.rollback(cp)
        ctx = {"alone": n_rooms == 1}
    else:
        f.open_routes()
    rest(f, ctx)
