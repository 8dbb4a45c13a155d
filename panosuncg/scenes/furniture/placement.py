"""The placement engine: items placed in one room against walls, in the open, or on top of others.

:class:`RoomFurnisher` rejects a pose if the item's footprint (the exact axis-aligned
extent of its rotated geometry) leaves the room's free floor, or meets another item or a
keep-out zone in an overlapping height range. Keep-outs are the door approaches, a >= 1 m
corridor from every door to the room's free centre (routed on the shared free-space model,
:mod:`panosuncg.scenes.freespace`), the centre itself, and the window reveals, so walkable
space and door access stay clear.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry import box as box2

from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.freespace import FreeSpace, least_cost_paths
from panosuncg.scenes.furniture.parts import Item
from panosuncg.scenes.geom import concat, rotz, transform
from panosuncg.scenes.layout import Plan
from panosuncg.scenes.materials import MaterialLibrary
from panosuncg.scenes.model import Room, SceneObject, make_object

__all__ = ["CENTRE_RADIUS", "CORRIDOR_WIDTH", "GAP", "Placed", "RoomFurnisher"]

CORRIDOR_WIDTH = 1.05
CENTRE_RADIUS = 0.45
GAP = 0.012  # minimum distance between items
ROUTE_BAND = (0.02, 2.0)  # heights (m) of the footprints that block a door corridor
WALL_MARGIN = 0.4  # m a door corridor keeps from the walls


@dataclass
class Placed:
    """An item placed in the world: ``x_world = R @ x_local + origin``."""

    item: Item
    R: np.ndarray
    origin: np.ndarray
    footprint: Polygon
    z0: float
    z1: float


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

        On the room's :class:`~panosuncg.scenes.freespace.FreeSpace` (``res`` grid, obstacles:
        the footprints placed so far in the body's height band, rugs excepted, grown by half
        the corridor width), the walkable cells also keep 0.4 m from the walls; the centre is
        the walkable cell farthest from everything, and each door front is joined to it by a
        least-cost path, buffered to :data:`CORRIDOR_WIDTH` and kept clear from then on.

        Returns:
            False (reserving nothing) if some door cannot reach the centre.
        """
        low, high = ROUTE_BAND
        obstacles = [p.footprint for p in self.placed if p.z0 < high and p.z1 > low]
        grown = (shapely.unary_union(obstacles).buffer(CORRIDOR_WIDTH / 2 + GAP, join_style="mitre")
                 if obstacles else None)
        fs = FreeSpace.from_polygons(self.inner, grown, res, low, high)
        walk = fs.free & fs.inside(self.inner.buffer(-WALL_MARGIN, join_style="mitre"))
        if not walk.any():
            return False
        ci = np.unravel_index(int(np.argmax(np.where(walk, fs.dist, -1.0))), walk.shape)
        centre = fs.to_world(np.array(ci))
        mcp, costs = least_cost_paths(np.where(walk, 1.0, np.inf), [ci])
        near = np.argwhere(walk)
        routes = []
        for front in self.door_fronts:
            j = fs.nearest_cell(front)
            if not walk[j]:
                dist = np.hypot(near[:, 0] - j[0], near[:, 1] - j[1])
                if dist.min() * res > 0.35:
                    return False
                j = tuple(near[int(np.argmin(dist))])
            if not np.isfinite(costs[j]):
                return False
            pts = fs.to_world(np.array(mcp.traceback(j)))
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


