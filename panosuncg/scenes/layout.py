"""Floor plans: rooms, doors and windows (2-D), and the structure meshes.

Homes (4+ rooms with a living room) follow the plan of real flats: a corridor spine
with the bedrooms, bathrooms and offices on both sides, each with a door onto it,
opening at one end into a living block that holds the living room and the kitchen
(open-plan: joined by a wide opening). Without a corridor (4 rooms), the private
rooms sit in a row along the living room. Room sizes come from per-type ranges of
real homes and the total floor area is held to ``LayoutConfig.floor_area``.
Smaller programs (1-3 rooms, the CI presets) tile a rectangle by recursive slicing
(a treemap of target areas). Rooms may become L-shaped (a notch or a corner block
given to a neighbour). Walls are centred on room boundaries, extruded with
manifold3d, and cut by door and window boxes; see ``docs/design/scenes.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import networkx as nx
import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

from panosuncg.errors import PanosuncgError
from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.config import LayoutConfig
from panosuncg.scenes.geom import Mesh, concat, quad
from panosuncg.scenes.geom import box as box3
from panosuncg.scenes.model import Door, Room, Window

AREA = {"living_room": (15.0, 26.0), "bedroom": (9.5, 15.0), "kitchen": (7.5, 12.5),
        "bathroom": (4.5, 7.0), "office": (7.5, 11.0), "corridor": (4.5, 7.0)}
MIN_SIDE = {"bathroom": 2.0, "corridor": 1.4}
MAX_ASPECT = {"corridor": 4.0}
HUBS = ("living_room", "corridor")
# Centreline areas (m^2) of the rooms of homes; bathrooms and corridors get theirs from widths.
HOME_AREA = {"living_room": (20.0, 46.0), "master": (13.0, 20.0), "bedroom": (9.5, 15.0),
             "kitchen": (8.0, 16.0), "office": (7.5, 12.0)}
HOME_MAX_AREA = {"bedroom": 20.5, "office": 14.0, "bathroom": 10.0, "kitchen": 16.0}  # caps for stretched rows
HOME_WIDTH = {"bathroom": (1.8, 2.5), "bedroom": (2.7, 5.5), "office": (2.4, 4.5), "kitchen": (2.5, 4.5)}
# Free-floor ranges (m^2) a home's rooms must keep after L-shaping; other types are free.
HOME_ROOM_RANGE = {"living_room": (18.0, 45.0), "bedroom": (9.0, 20.0), "office": (7.0, 15.0),
                   "kitchen": (7.0, 20.0), "bathroom": (3.5, 11.0)}
SIDE_DEPTH = (3.3, 4.6)  # depth of the rows of private rooms (m)
OPEN_WIDTH = 1.6  # openings wider than this are open plan: no casing, no leaf
SNAP = 0.05
L_ARM = 1.9  # minimum width of each arm of an L-shaped room


@dataclass
class Plan:
    """The 2-D floor plan plus the heights and wall thickness of one scene."""

    rooms: list[Room]
    doors: list[Door]
    windows: list[Window]
    wall_thickness: float
    height: float

    def polygons(self) -> list[Polygon]:
        return [Polygon(r.polygon) for r in self.rooms]

    def interiors(self) -> list[Polygon]:
        return [Polygon(r.interior) for r in self.rooms]


def room_types(rng: np.random.Generator, n: int) -> list[str]:
    """An apartment program of ``n`` rooms; the first is the living room (the hub)."""
    if n == 1:
        return ["living_room"]
    types = ["living_room", str(rng.choice(["bedroom", "bedroom", "kitchen"]))]
    rest = ["kitchen" if types[1] == "bedroom" else "bedroom", "bathroom",
            str(rng.choice(["office", "bedroom", "corridor"])), str(rng.choice(["corridor", "office", "bedroom"]))]
    return types + rest[: n - 2]


def home_types(rng: np.random.Generator, n: int) -> list[str]:
    """A home program of ``n >= 4`` rooms: living room, kitchen, a bedroom and a bathroom,
    from 5 rooms a corridor, then bedrooms, offices (at most 2) and a second bathroom."""
    types = ["living_room", "kitchen", "bedroom", "bathroom"]
    if n >= 5:
        types.insert(2, "corridor")
    while len(types) < n:
        pick = str(rng.choice(["bedroom", "bedroom", "office", "bathroom"]))
        if (pick == "bathroom" and types.count("bathroom") >= 2) or (pick == "office" and types.count("office") >= 2):
            pick = "bedroom"
        types.append(pick)
    return types


def _snap(x: float) -> float:
    return round(round(x / SNAP) * SNAP, 6)


def _slice(rect, items, rng, out) -> None:
    """Recursively cut ``rect`` = (x0, y0, x1, y1) into rectangles proportional to item areas."""
    if len(items) == 1:
        out[items[0][0]] = rect
        return
    areas = np.array([a for _, a in items])
    cum = np.cumsum(areas)[:-1] / areas.sum()
    k = int(np.argmin(np.abs(cum - 0.5) + rng.uniform(0, 0.15, len(cum)))) + 1
    ratio = cum[k - 1]
    x0, y0, x1, y1 = rect
    vertical = (x1 - x0) > (y1 - y0) if abs((x1 - x0) - (y1 - y0)) > 0.5 else rng.random() < 0.5
    if vertical:
        c = _snap(x0 + ratio * (x1 - x0))
        _slice((x0, y0, c, y1), items[:k], rng, out)
        _slice((c, y0, x1, y1), items[k:], rng, out)
    else:
        c = _snap(y0 + ratio * (y1 - y0))
        _slice((x0, y0, x1, c), items[:k], rng, out)
        _slice((x0, c, x1, y1), items[k:], rng, out)


def _rect_ok(rect, rtype: str) -> bool:
    w, h = rect[2] - rect[0], rect[3] - rect[1]
    return min(w, h) >= MIN_SIDE.get(rtype, 2.2) and max(w, h) / min(w, h) <= MAX_ASPECT.get(rtype, 2.2)


def _segments(geom) -> list[tuple[np.ndarray, np.ndarray]]:
    """Straight segments of a (multi)line geometry, collinear neighbours merged."""
    lines = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, LineString) and not g.is_empty]
    if not lines:
        return []
    merged = shapely.line_merge(shapely.MultiLineString(lines)) if len(lines) > 1 else lines[0]
    segs = []
    for line in getattr(merged, "geoms", [merged]):
        c = np.asarray(line.coords)
        d0, d1 = c[1:-1] - c[:-2], c[2:] - c[1:-1]
        turn = np.abs(d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]) > 1e-9
        keep = [0, *(np.nonzero(turn)[0] + 1), len(c) - 1]
        c = c[keep]
        segs += [(c[i], c[i + 1]) for i in range(len(c) - 1)]
    return segs


def _shared(a: Polygon, b: Polygon):
    segs = _segments(a.boundary.intersection(b.boundary))
    return max(segs, key=lambda s: np.linalg.norm(s[1] - s[0]), default=None)


def _opening_on(seg, width: float, margin: float, rng) -> tuple[tuple[float, float], int] | None:
    """Random centre of an opening of ``width`` on an axis-aligned segment, ``margin`` from its ends."""
    p, q = seg
    length = float(np.linalg.norm(q - p))
    if length - width - 2 * margin < 1e-9:
        return None
    s = rng.uniform(margin + width / 2, length - margin - width / 2)
    c = p + (q - p) / length * s
    axis = 0 if abs(q[0] - p[0]) > abs(q[1] - p[1]) else 1
    return (_snap(c[0]) if axis == 0 else round(float(c[0]), 6),
            _snap(c[1]) if axis == 1 else round(float(c[1]), 6)), axis


def generate_plan(rng: np.random.Generator, cfg: LayoutConfig) -> Plan:
    """Draw a floor plan; raises PanosuncgError if the parameters admit none."""
    n = int(rng.integers(cfg.rooms[0], cfg.rooms[1] + 1))
    types = list(cfg.room_types) if cfg.room_types else (room_types(rng, n) if n <= 3 else home_types(rng, n))
    t = _snap(rng.uniform(*cfg.wall_thickness) / 2) * 2 or cfg.wall_thickness[0]
    height = round(float(rng.uniform(*cfg.ceiling_height)), 3)
    if len(types) >= 4 and "living_room" in types:
        return _home_plan(rng, cfg, types, t, height)
    for _attempt in range(200):
        scale = rng.uniform(*cfg.area_scale)
        areas = [rng.uniform(*AREA[ty]) * scale for ty in types]
        order = rng.permutation(len(types))
        total = sum(areas)
        aspect = rng.uniform(1.0, 1.7)
        W = _snap(np.sqrt(total * aspect))
        D = _snap(total / W)
        rects: dict[int, tuple] = {}
        _slice((0.0, 0.0, W, D), [(int(i), areas[i]) for i in order], rng, rects)
        if not all(_rect_ok(rects[i], types[i]) for i in range(len(types))):
            continue
        polys = [box(*rects[i]) for i in range(len(types))]
        plan = _finish(rng, cfg, types, polys, rects, t, height, W, D)
        if plan is not None:
            return plan
    raise PanosuncgError(f"no floor plan found for room types {types}; relax layout parameters")


def _home_plan(rng, cfg: LayoutConfig, types, t, height) -> Plan:
    """A home: corridor spine (or, without a corridor, a row along the living room) and a
    living block, redrawn until the free floor is within ``cfg.floor_area``."""
    boost = 1.0
    lo, hi = cfg.floor_area
    for _attempt in range(80):
        scale = rng.uniform(*cfg.area_scale) * boost
        boxes = _spine(rng, cfg, types, scale) if "corridor" in types else _two_band(rng, types, scale)
        if boxes is None:
            continue
        polys = [orient(box(*b), 1.0) for b in boxes]
        polys = _transfer(rng, cfg, types, polys, fixed=("bathroom", "corridor"))
        plan = _connect_home(rng, cfg, types, polys, t, height)
        if plan is None or not all(HOME_ROOM_RANGE.get(r.type, (0, np.inf))[0] <= r.area
                                   <= HOME_ROOM_RANGE.get(r.type, (0, np.inf))[1] for r in plan.rooms):
            continue
        total = sum(r.area for r in plan.rooms)
        if total < lo:
            boost *= min(1.25, 1.02 * lo / total)
        elif total > hi:
            boost *= max(0.8, 0.98 * hi / total)
        else:
            return plan
    raise PanosuncgError(f"no floor plan of {lo:g}-{hi:g} m^2 found for room types {types}; relax layout parameters")


def _max_width(ty: str, depth: float) -> float:
    return HOME_MAX_AREA.get(ty, HOME_MAX_AREA["bedroom"]) / depth


def _private_widths(rng, types, rooms, depth: float, scale: float, master) -> list[float]:
    """Widths (m, along the row) of private rooms in a row of ``depth``."""
    out = []
    for i in rooms:
        ty = types[i]
        if ty == "bathroom":
            out.append(_snap(rng.uniform(*HOME_WIDTH["bathroom"]) * np.sqrt(scale)))
            continue
        area = rng.uniform(*HOME_AREA["master" if i == master else ty if ty in HOME_AREA else "bedroom"]) * scale
        lo, hi = HOME_WIDTH.get(ty, HOME_WIDTH["bedroom"])
        out.append(_snap(np.clip(area / depth, lo, max(lo, min(hi, _max_width(ty, depth))))))
    return out


def _living_block(rng, types, living, kitchen, x0, y0, y1, scale, kd_max=(np.inf, np.inf)) -> dict[int, tuple]:
    """Living room and kitchen in the block ``x >= x0``, ``y0 <= y <= y1``: stacked along y
    (the kitchen at one end, at most ``kd_max`` (low end, high end) deep, so the corridor
    still ends in the living room) if the block is tall enough, else side by side along x."""
    hb = y1 - y0
    a_l = rng.uniform(*HOME_AREA["living_room"]) * scale
    a_k = rng.uniform(*HOME_AREA["kitchen"]) * scale if kitchen is not None else 0.0
    out = {}
    ends = [e for e in (0, 1) if min(kd_max[e], hb - 3.6) >= 2.5]
    if kitchen is not None and ends:
        end = ends[int(rng.integers(len(ends)))]
        w = _snap(np.clip((a_l + a_k) / hb, 3.6, 9.0))
        kd = _snap(np.clip(a_k / w, 2.5, min(kd_max[end], hb - 3.6)))
        if end == 0:
            out[kitchen], out[living] = (x0, y0, x0 + w, y0 + kd), (x0, y0 + kd, x0 + w, y1)
        else:
            out[kitchen], out[living] = (x0, y1 - kd, x0 + w, y1), (x0, y0, x0 + w, y1 - kd)
        return out
    w = _snap(np.clip(a_l / hb, 3.6, 9.0))
    out[living] = (x0, y0, x0 + w, y1)
    if kitchen is not None:
        kw = _snap(np.clip(a_k / hb, 2.5, 4.5))
        out[kitchen] = (x0 + w, y0, x0 + w + kw, y1)
    return out


def _spine(rng, cfg: LayoutConfig, types, scale) -> list[tuple] | None:
    """Rectangles (x0, y0, x1, y1) of a corridor ``[0, L] x [0, c]`` with private rooms on
    both sides (south: y < 0, north: y > c), ending at ``x = L`` in the living block."""
    n = len(types)
    living, corridor = types.index("living_room"), types.index("corridor")
    kitchen = types.index("kitchen") if "kitchen" in types else None
    private = [i for i in range(n) if i not in (living, corridor, kitchen)]
    master = next((i for i in private if types[i] == "bedroom"), None)
    c = _snap(rng.uniform(*cfg.corridor_width))
    depth = [_snap(rng.uniform(*SIDE_DEPTH)) for _ in range(2)]
    mean_w = {i: (2.3 if types[i] == "bathroom" else 3.4) for i in private}
    sides: list[list[int]] = [[], []]
    for i in sorted(private, key=lambda i: (-mean_w[i], i)):
        load = [sum(mean_w[j] for j in s) for s in sides]
        k = int(np.argmin(load)) if load[0] != load[1] else int(rng.integers(2))
        sides[k].append(i)
    sides = [[s[j] for j in rng.permutation(len(s))] for s in sides]
    widths = [_private_widths(rng, types, s, depth[k], scale, master) for k, s in enumerate(sides)]
    length = max(sum(w) for w in widths)
    rects: dict[int, tuple] = {}
    for k, (s, w) in enumerate(zip(sides, widths, strict=True)):
        total = sum(w)
        stretch = [j for j, i in enumerate(s) if types[i] != "bathroom"]
        extra = (length - total) / max(1, len(stretch))
        if stretch and 0 < extra and all(w[j] + extra <= min(HOME_WIDTH.get(types[s[j]], HOME_WIDTH["bedroom"])[1],
                                                             _max_width(types[s[j]], depth[k])) for j in stretch):
            # stretch the row to the corridor's length
            w = [x + extra if j in stretch else x for j, x in enumerate(w)]
        x1 = length
        for j, (i, wi) in enumerate(zip(s, w, strict=True)):
            x0 = 0.0 if j == len(s) - 1 and abs(sum(w) - length) < 1e-6 else _snap(x1 - wi)
            rects[i] = (x0, -depth[0], x1, 0.0) if k == 0 else (x0, c, x1, c + depth[1])
            x1 = x0
        if not s:
            depth[k] = 0.0
    if length < 2.0:
        return None
    rects[corridor] = (0.0, 0.0, length, c)
    rects.update(_living_block(rng, types, living, kitchen, length, -depth[0], c + depth[1], scale,
                               kd_max=(depth[0], depth[1])))
    return [rects[i] for i in range(n)]


def _two_band(rng, types, scale) -> list[tuple] | None:
    """Rectangles of a living room (and kitchen) band ``y in [0, Dp]`` with the private rooms
    in a row above the living room, each opening onto it."""
    n = len(types)
    living = types.index("living_room")
    kitchen = types.index("kitchen") if "kitchen" in types else None
    private = [i for i in range(n) if i not in (living, kitchen)]
    master = next((i for i in private if types[i] == "bedroom"), None)
    dp, dq = _snap(rng.uniform(3.8, 5.5)), _snap(rng.uniform(*SIDE_DEPTH))
    widths = _private_widths(rng, types, private, dq, scale, master)
    a_l = rng.uniform(*HOME_AREA["living_room"]) * scale
    wl = _snap(max(a_l / dp, sum(widths)))
    kw = _snap(np.clip(rng.uniform(*HOME_AREA["kitchen"]) * scale / dp, 2.5, 4.5)) if kitchen is not None else 0.0
    rects = {living: (kw, 0.0, kw + wl, dp)}
    if kitchen is not None:
        rects[kitchen] = (0.0, 0.0, kw, dp)
    x1 = kw + wl
    for i, w in zip(private, widths, strict=True):
        rects[i] = (_snap(x1 - w), dp, x1, dp + dq)
        x1 = _snap(x1 - w)
    if rng.random() < 0.5:  # mirror: the kitchen at the other end
        right = kw + wl
        rects = {i: (right - r[2], r[1], right - r[0], r[3]) for i, r in rects.items()}
    return [rects[i] for i in range(n)]


def _connect_home(rng, cfg: LayoutConfig, types, polys, t, height) -> Plan | None:
    """Doors of a home: private rooms onto the corridor (else the living room), the corridor
    into the living room through a cased passage, and the kitchen open-plan to the living room
    (a wide opening, often full height) or through a door."""
    n = len(types)
    door_h = round(float(rng.uniform(*cfg.door_height)), 3)
    margin = t / 2 + 0.12
    living = types.index("living_room")
    corridor = types.index("corridor") if "corridor" in types else None
    doors: list[Door] = []

    def door_between(a: int, b: int) -> bool:
        seg = _shared(polys[a], polys[b])
        if seg is None:
            return False
        w = float(_snap(rng.uniform(*cfg.door_width)))
        at = _opening_on(seg, w, margin, rng)
        if at is None:
            return False
        doors.append(Door(at[0], at[1], w, door_h, (a, b)))
        return True

    for i in range(n):
        if i == living or i == corridor:
            continue
        if types[i] == "kitchen" and i == (types.index("kitchen")):
            seg = _shared(polys[living], polys[i])
            length = 0.0 if seg is None else float(np.linalg.norm(seg[1] - seg[0]))
            wide = _snap(length * rng.uniform(0.55, 0.9))
            if seg is not None and rng.random() < cfg.open_plan_probability and wide > OPEN_WIDTH + 0.2:
                at = _opening_on(seg, wide, t / 2 + 0.25, rng)
                if at is not None:
                    full = rng.random() < 0.5
                    h = height if full else round(float(max(door_h, height - rng.uniform(0.2, 0.45))), 3)
                    doors.append(Door(at[0], at[1], wide, h, (living, i)))
                    continue
            if door_between(living, i) or (corridor is not None and door_between(corridor, i)):
                continue
            return None
        if not ((corridor is not None and door_between(corridor, i)) or door_between(living, i)):
            return None
    if corridor is not None:
        seg = _shared(polys[corridor], polys[living])
        if seg is None:
            return None
        length = float(np.linalg.norm(seg[1] - seg[0]))
        p, q = seg
        mid = (p + q) / 2
        axis = 0 if abs(q[0] - p[0]) > abs(q[1] - p[1]) else 1
        w = min(OPEN_WIDTH, _snap(length - t - 0.15))
        if w < 0.9:
            return None
        doors.append(Door((round(float(mid[0]), 6), round(float(mid[1]), 6)), axis, w, door_h, (corridor, living)))
    return _complete(rng, cfg, types, polys, doors, t, height, float(_snap(rng.uniform(*cfg.door_width))), door_h, margin)


def _notch(rng, cfg, types, rects, W, D) -> list[Polygon]:
    polys = []
    for i, ty in enumerate(types):
        x0, y0, x1, y1 = rects[i]
        poly = box(x0, y0, x1, y1)
        w, h = x1 - x0, y1 - y0
        corners = [(cx, cy) for cx in (x0, x1) for cy in (y0, y1)
                   if cx in (0.0, W) and cy in (0.0, D)]
        if ty in ("living_room", "bedroom", "kitchen", "office") and corners and w * h >= 9 \
                and rng.random() < cfg.l_shape_probability:
            cx, cy = corners[int(rng.integers(len(corners)))]
            a = _snap(rng.uniform(0.3, 0.5) * w)
            b = _snap(rng.uniform(0.3, 0.5) * h)
            if w - a >= L_ARM and h - b >= L_ARM and a >= 0.9 and b >= 0.9:
                nx0 = cx - a if cx == x1 else x0
                ny0 = cy - b if cy == y1 else y0
                poly = _clean(poly.difference(box(nx0, ny0, nx0 + a, ny0 + b)))
        polys.append(orient(poly, 1.0))
    return _transfer(rng, cfg, types, polys)


def _clean(p):
    """Snap to a 1e-6 m grid and drop collinear vertices (exact shared edges between rooms)."""
    return shapely.simplify(shapely.set_precision(p, 1e-6), 0.0)


def _arms_ok(p) -> bool:
    """A single simple polygon of at most 6 corners (rectangle or L) with no part thinner than L_ARM."""
    if not isinstance(p, Polygon) or p.interiors or len(p.exterior.coords) - 1 > 6:
        return False
    core = p.buffer(-L_ARM / 2 + 1e-6, join_style="mitre")
    return isinstance(core, Polygon) and not core.is_empty and \
        core.buffer(L_ARM / 2 - 1e-6, join_style="mitre").area >= 0.99 * p.area


def _transfer(rng, cfg, types, polys, fixed=("bathroom",)) -> list[Polygon]:
    """Give a corner block of one room to its neighbour: both become L-shaped (or stay rectangles).

    Rooms of the ``fixed`` types keep their rectangles."""
    n = len(polys)
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j
             and types[i] not in fixed and types[j] not in fixed]
    for k in rng.permutation(len(pairs)):
        if rng.random() >= cfg.l_shape_probability * 0.5:
            continue
        i, j = pairs[k]
        seg = _shared(polys[i], polys[j])
        if seg is None:
            continue
        p, q = seg
        axis = 0 if abs(q[0] - p[0]) > abs(q[1] - p[1]) else 1  # direction of the shared wall
        x0, y0, x1, y1 = polys[i].bounds
        ext = (x1 - x0, y1 - y0)
        along = rng.uniform(0.3, 0.6) * ext[axis]
        depth = _snap(rng.uniform(0.3, 0.45) * ext[1 - axis])
        lo, hi = min(p[axis], q[axis]), max(p[axis], q[axis])
        start = lo if rng.random() < 0.5 else hi - along
        start, end = _snap(max(lo, start)), _snap(min(hi, start + along))
        if end - start < 0.9 or depth < 0.9:
            continue
        c = p[1 - axis]
        inward = 1.0 if polys[i].centroid.coords[0][1 - axis] > c else -1.0
        d0, d1 = sorted((c, c + inward * depth))
        block = box(start, d0, end, d1) if axis == 0 else box(d0, start, d1, end)
        a = _clean(polys[i].difference(block))
        b = _clean(polys[j].union(block))
        if _arms_ok(a) and _arms_ok(b):
            polys[i], polys[j] = orient(a, 1.0), orient(b, 1.0)
    return polys


def _finish(rng, cfg: LayoutConfig, types, polys, rects, t, height, W, D) -> Plan | None:
    polys = _notch(rng, cfg, types, rects, W, D)
    n = len(types)
    door_w = [float(_snap(rng.uniform(*cfg.door_width))) for _ in range(n * 2)]
    door_h = round(float(rng.uniform(*cfg.door_height)), 3)
    margin = t / 2 + 0.12
    g = nx.Graph()
    g.add_nodes_from(range(n))
    for i in range(n):
        for j in range(i + 1, n):
            seg = _shared(polys[i], polys[j])
            if seg is None or np.linalg.norm(seg[1] - seg[0]) < max(door_w) + 2 * margin:
                continue
            hub = (types[i] in HUBS) + (types[j] in HUBS)
            w = 1.0 + (2.0 - hub) * 2.0 + rng.uniform(0, 0.5)
            if hub == 0 and {"bathroom", "bedroom"} & {types[i], types[j]}:
                w += 4.0  # private rooms open onto the living room or the corridor if they can
            g.add_edge(i, j, weight=w, seg=seg)
    if n > 1 and not nx.is_connected(g):
        return None
    edges = list(nx.minimum_spanning_edges(g, data=True)) if n > 1 else []
    tree = {(a, b) for a, b, _ in edges}
    for a, b, d in g.edges(data=True):
        private = {"bathroom", "bedroom"} & {types[a], types[b]}
        if (a, b) not in tree and (b, a) not in tree and not private and rng.random() < cfg.extra_door_probability:
            edges.append((a, b, d))
    doors = []
    for k, (a, b, d) in enumerate(edges):
        at = _opening_on(d["seg"], door_w[k], margin, rng)
        if at is None:
            return None
        doors.append(Door(at[0], at[1], door_w[k], door_h, (a, b)))
    return _complete(rng, cfg, types, polys, doors, t, height, door_w[-1], door_h, margin)


def _complete(rng, cfg: LayoutConfig, types, polys, doors, t, height, entrance_w, door_h, margin) -> Plan | None:
    """Add the entrance door (on the corridor or the living room) and the windows; build the rooms."""
    footprint = unary_union(polys)
    exterior = [_segments(p.boundary.intersection(footprint.boundary)) for p in polys]
    if cfg.entrance_door:
        hubs = [types.index("corridor")] if "corridor" in types else [0]
        if "living_room" in types and len(types) >= 4:  # homes: else from the living room
            hubs.append(types.index("living_room"))
        for hub in hubs:
            at = None
            for seg in rng.permutation(len(exterior[hub])):
                at = _opening_on(exterior[hub][seg], entrance_w, margin + 0.1, rng)
                if at is not None:
                    doors.append(Door(at[0], at[1], entrance_w, door_h, (hub, -1)))
                    break
            if at is not None:
                break
    windows = _windows(rng, cfg, types, polys, exterior, footprint, doors, t, height)
    rooms = []
    for i, (ty, p) in enumerate(zip(types, polys, strict=True)):
        inner = orient(p.buffer(-t / 2, join_style="mitre"), 1.0)
        if not isinstance(inner, Polygon) or inner.is_empty:
            return None
        centre = shapely.ops.polylabel(inner, tolerance=0.05)
        rooms.append(Room(i, ty, [tuple(map(float, c)) for c in p.exterior.coords[:-1]],
                          [tuple(map(float, c)) for c in inner.exterior.coords[:-1]],
                          height, (float(centre.x), float(centre.y)), float(inner.area)))
    return Plan(rooms, doors, windows, float(t), height)


def _windows(rng, cfg, types, polys, exterior, footprint, doors, t, height) -> list[Window]:
    windows = []
    door_zones = unary_union([Point(d.center).buffer(d.width / 2 + 0.4) for d in doors]) if doors else None
    for i, segs in enumerate(exterior):
        k = int(rng.integers(cfg.windows_per_room[0], cfg.windows_per_room[1] + 1))
        if types[i] in ("bathroom", "corridor"):
            k = min(k, 1)
        elif polys[i].area > 28.0:  # large living rooms: one more
            k += 1
        segs = [s for s in segs if np.linalg.norm(s[1] - s[0]) > 1.6]
        for _ in range(k * 4):
            if len([w for w in windows if w.room == i]) >= k or not segs:
                break
            seg = segs[int(rng.integers(len(segs)))]
            width = _snap(rng.uniform(0.7, 1.0 if types[i] == "bathroom" else 1.9))
            at = _opening_on(seg, width, t / 2 + 0.45, rng)
            if at is None:
                continue
            (cx, cy), axis = at
            span = LineString([(cx - width / 2, cy), (cx + width / 2, cy)] if axis == 0
                              else [(cx, cy - width / 2), (cx, cy + width / 2)])
            if door_zones is not None and span.intersects(door_zones):
                continue
            if any(span.distance(Point(w.center)) < w.width / 2 + 0.5 for w in windows):
                continue
            nrm = np.array([0.0, 1.0]) if axis == 0 else np.array([1.0, 0.0])
            if footprint.contains(Point(np.array([cx, cy]) + 0.2 * nrm)):
                nrm = -nrm
                if footprint.contains(Point(np.array([cx, cy]) + 0.2 * nrm)):
                    continue  # the building on both sides: an inner wall that looked exterior
            if types[i] == "kitchen":  # above the worktops
                sill = round(float(rng.uniform(1.0, 1.15)), 3)
            else:
                sill = round(float(rng.uniform(0.5, 0.7) if types[i] == "living_room" and rng.random() < 0.3
                                   else rng.uniform(0.8, 1.0)), 3)
            top = round(float(min(height - 0.25, rng.uniform(2.0, 2.3))), 3)
            windows.append(Window(i, (cx, cy), axis, width, sill, top, (float(nrm[0]), float(nrm[1]))))
    return windows


# ----------------------------------------------------------------------------- structure meshes

def _cross_section(poly) -> manifold3d.CrossSection:
    contours = []
    for p in getattr(poly, "geoms", [poly]):
        p = orient(p, 1.0)
        contours.append(np.asarray(p.exterior.coords[:-1], dtype=np.float64))
        contours += [np.asarray(r.coords[:-1], dtype=np.float64) for r in p.interiors]
    return manifold3d.CrossSection(contours, manifold3d.FillRule.Positive)


def _opening_box(center, axis, width, z0, z1, depth) -> manifold3d.Manifold:
    size = (width, depth, z1 - z0) if axis == 0 else (depth, width, z1 - z0)
    return manifold3d.Manifold.cube(size, center=True).translate((center[0], center[1], (z0 + z1) / 2))


def wall_solid(plan: Plan) -> Mesh:
    """All walls as one watertight mesh: centred on room outlines, cut by doors and windows."""
    t, H = plan.wall_thickness, plan.height
    rings = [p.exterior.buffer(t / 2, cap_style="flat", join_style="mitre") for p in plan.polygons()]
    solid = manifold3d.Manifold.extrude(_cross_section(unary_union(rings)), H)
    # A full-height opening (open plan) cuts through the top: no coplanar faces at z = H.
    cuts = [_opening_box(d.center, d.axis, d.width, -0.1, d.height if d.height < H else H + 0.1, 2 * t + 0.1)
            for d in plan.doors]
    cuts += [_opening_box(w.center, w.axis, w.width, w.sill, w.top, 2 * t + 0.1) for w in plan.windows]
    for c in cuts:
        solid = solid - c
    m = solid.to_mesh()
    return np.asarray(m.vert_properties[:, :3], dtype=np.float64), np.asarray(m.tri_verts, dtype=np.int64)


def split_walls(plan: Plan, mesh: Mesh) -> dict[int, Mesh]:
    """Wall faces grouped by the room they face (-1: outside), for per-room wall materials."""
    v, f = mesh
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
    probe = tri.mean(1)[:, :2] + n[:, :2] * (plan.wall_thickness * 0.5 + 0.02) * (np.abs(n[:, 2]) < 0.5)[:, None]
    owner = np.full(len(f), -1)
    for i, p in enumerate(plan.polygons()):
        owner[(owner < 0) & shapely.contains_xy(p, probe[:, 0], probe[:, 1])] = i
    return {int(i): (v, f[owner == i]) for i in np.unique(owner)}


def floor_mesh(poly: Polygon, z: float, up: bool) -> Mesh:
    """Triangulated flat polygon at height ``z``, facing +z if ``up`` else -z."""
    poly = orient(poly, 1.0)
    loops = [np.asarray(poly.exterior.coords[:-1])] + [np.asarray(r.coords[:-1]) for r in poly.interiors]
    f = np.asarray(manifold3d.triangulate(loops), dtype=np.int64)
    v2 = np.concatenate(loops)
    v = np.column_stack([v2, np.full(len(v2), z)])
    return v, (f if up else f[:, ::-1])


def door_frame(plan: Plan, d: Door) -> Mesh:
    """Casings (two jambs and a head) on both faces of the wall around an opening."""
    t, cw, proud = plan.wall_thickness, 0.07, 0.016
    parts = []
    for side in (-1, 1):
        a, b = sorted((side * (t / 2 + 0.001), side * (t / 2 + proud)))
        for u0, u1, z0, z1 in ((-d.width / 2 - cw, -d.width / 2, 0.0, d.height + cw),
                               (d.width / 2, d.width / 2 + cw, 0.0, d.height + cw),
                               (-d.width / 2, d.width / 2, d.height, d.height + cw)):
            parts.append(_along(d.center, d.axis, (u0, u1), (a, b), (z0, z1)))
    return concat(parts)


def door_leaf(plan: Plan, d: Door) -> tuple[Mesh, Mesh]:
    """A closed door in the opening (the entrance) and its handles."""
    leaf = _along(d.center, d.axis, (-d.width / 2 + 0.004, d.width / 2 - 0.004), (-0.022, 0.022), (0.006, d.height - 0.004))
    u = d.width / 2 - 0.12
    handles = concat([_along(d.center, d.axis, (u - 0.06, u + 0.06), sorted((s * 0.03, s * 0.075)), (1.0, 1.03))
                      for s in (-1, 1)])
    return leaf, handles


def window_frame(plan: Plan, w: Window) -> tuple[Mesh, Mesh]:
    """Frame bars inside the opening (plus a mullion) and the interior sill board."""
    t, b = plan.wall_thickness, 0.05
    depth = (-0.03, 0.03)
    hw = w.width / 2 - 0.001
    z0, z1 = w.sill + 0.001, w.top - 0.001
    bars = [(-hw, -hw + b, z0, z1), (hw - b, hw, z0, z1), (-hw, hw, z0, z0 + b), (-hw, hw, z1 - b, z1)]
    if w.width > 1.0:
        bars.append((-b / 2, b / 2, z0, z1))
    frame = concat([_along(w.center, w.axis, (u0, u1), depth, (za, zb)) for u0, u1, za, zb in bars])
    inward = -1.0 * (w.normal[1] if w.axis == 0 else w.normal[0])
    a, c = sorted((inward * (t / 2 + 0.001), inward * (t / 2 + 0.045)))
    sill = _along(w.center, w.axis, (-w.width / 2 - 0.05, w.width / 2 + 0.05), (a, c), (w.sill - 0.03, w.sill))
    return frame, sill


def window_view(plan: Plan, w: Window) -> Mesh:
    """The emissive 'outside' panel behind a window, facing into the room.

    It extends well beyond the opening so that views from inside rarely slip past it,
    but stops short of the building where the footprint turns (L-shaped outlines).
    """
    t, m, dist = plan.wall_thickness, 1.6, 0.5
    c2, n2 = np.asarray(w.center), np.asarray(w.normal)
    along2 = np.array([1.0, 0.0]) if w.axis == 0 else np.array([0.0, 1.0])
    base = c2 + n2 * (t / 2 + dist)
    line = LineString([base - along2 * (w.width / 2 + m), base + along2 * (w.width / 2 + m)])
    keep = line.difference(unary_union(plan.polygons()).buffer(t / 2 + 0.05, join_style="mitre"))
    z0, z1 = max(0.0, w.sill - m), w.top + m
    if keep.is_empty:
        # Another wing of the building stands within ~0.5 m of the window: the panel goes
        # just outside the opening, barely larger than it.
        base, e = c2 + n2 * (t / 2 + 0.01), 0.05
        (ax, ay), (bx, by) = base - along2 * (w.width / 2 + e), base + along2 * (w.width / 2 + e)
        z0, z1 = w.sill - e, w.top + e
    else:
        piece = min(getattr(keep, "geoms", [keep]), key=lambda g: g.distance(Point(base)))
        (ax, ay), (bx, by) = piece.coords[0], piece.coords[-1]
    p0, du = np.array([ax, ay, z0]), np.array([bx - ax, by - ay, 0.0])
    dv = np.array([0.0, 0.0, z1 - z0])
    if np.dot(np.cross(du, dv), [*n2, 0.0]) > 0:  # face the room
        p0, du = p0 + du, -du
    return quad(p0, du, dv)


def _along(center, axis, u, d, z) -> Mesh:
    """Box spanning ``u`` along a wall of direction ``axis``, ``d`` across it, ``z`` in height."""
    cx, cy = center
    if axis == 0:
        return box3((cx + u[0], cy + d[0], z[0]), (cx + u[1], cy + d[1], z[1]))
    return box3((cx + d[0], cy + u[0], z[0]), (cx + d[1], cy + u[1], z[1]))


def ceiling_lights(plan: Plan, room: Room, fraction: float) -> list[tuple[Mesh, Mesh]]:
    """Recessed square light panels spread over a room's ceiling: (fixture box, emitting quad facing down)."""
    inner = Polygon(room.interior)
    k = max(1, int(np.ceil(room.area / 10.0)))
    s = float(np.clip(np.sqrt(fraction * room.area / k), 0.3, 1.0))
    safe = inner.buffer(-(s / 2 + 0.35))
    if safe.is_empty:
        safe = inner.buffer(-(s / 2 + 0.05))
    x0, y0, x1, y1 = safe.bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, 9), np.linspace(y0, y1, 9))
    cand = np.column_stack([gx.ravel(), gy.ravel()])
    cand = cand[shapely.contains_xy(safe, cand[:, 0], cand[:, 1])] if not safe.is_empty else np.array([room.centre])
    if len(cand) == 0:
        cand = np.array([room.centre])
    chosen = [cand[np.argmin(np.linalg.norm(cand - np.array(room.centre), axis=1))]]
    while len(chosen) < min(k, len(cand)):
        dmin = np.min(np.linalg.norm(cand[:, None] - np.array(chosen)[None], axis=2), axis=1)
        chosen.append(cand[np.argmax(dmin)])
    H, out = room.ceiling_height, []
    for cx, cy in chosen:
        fixture = box3((cx - s / 2 - 0.03, cy - s / 2 - 0.03, H - 0.03), (cx + s / 2 + 0.03, cy + s / 2 + 0.03, H))
        emitter = quad((cx - s / 2, cy - s / 2, H - 0.031), (0.0, s, 0.0), (s, 0.0, 0.0))
        out.append((fixture, emitter))
    return out


STRUCTURE_CLASS = {k: CLASS_ID[k] for k in ("wall", "floor", "ceiling", "door", "window", "light", "outside")}
