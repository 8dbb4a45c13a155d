"""Room programs: which objects go in which room type, and how they are grouped.

Each room type has an anchor (the piece the room is arranged around: bed, sofa, kitchen
run...), placed before the free centre and the door corridors are fixed
(:meth:`~panosuncg.scenes.furniture.placement.RoomFurnisher.open_routes`), and the rest,
placed around them; :data:`PROGRAMS` maps a room type to its (anchor, rest) pair.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from panosuncg.scenes.furniture.items import (
    basket,
    bathtub,
    bed,
    bookshelf,
    bottles,
    box_stack,
    cabinet,
    cabinet_box,
    chair,
    clutter,
    coat_hooks,
    counter,
    desk,
    floor_lamp,
    kitchen_item,
    laptop,
    monitor,
    nightstand,
    office_chair,
    pendant,
    picture,
    plant,
    pouf,
    refrigerator,
    rug,
    sink,
    sofa,
    table,
    table_lamp,
    toilet,
    wall_clock,
    wardrobe,
    wood_slot,
)
from panosuncg.scenes.furniture.parts import quarter_turned
from panosuncg.scenes.furniture.placement import Placed, RoomFurnisher
from panosuncg.scenes.geom import rotz
from panosuncg.scenes.materials import Slot

__all__ = ["PROGRAMS", "Program", "furnish_room"]

PAINTINGS = (Slot.PAINTING_0, Slot.PAINTING_1, Slot.PAINTING_2)
Program = Callable[[RoomFurnisher, dict], None]


def _segments_facing(f: RoomFurnisher, n: np.ndarray):
    return [s for s in f.walls if np.dot(s[2], n) > 0.9]


def _pictures(f: RoomFurnisher, count: int, prefer=None) -> None:
    for k in range(count):
        it = picture(f.rng, PAINTINGS[int(f.rng.integers(len(PAINTINGS)))])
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


def _bed_group(f: RoomFurnisher, ctx: dict) -> None:
    """Bed with its head against a wall (else its side), nightstands and lamps beside it."""
    rng = f.rng
    slot = wood_slot(rng) if rng.random() < 0.7 else Slot.FABRIC_B
    b = None
    for variant in ("head", "head", "side", "side")[min(ctx.get("attempt", 0), 2):]:
        it = bed(rng, slot)
        if variant == "side":
            it = quarter_turned(it)
        b = f.on_wall(it, tries=25, gap=0.01)
        if b is not None:
            break
    if b is None:
        return
    ctx["bed"] = b
    slot = wood_slot(rng)
    for side in ((-1, 1) if variant == "head" else (int(rng.choice([-1, 1])),)):
        if f.chance(0.9):
            ns = f.beside(nightstand(rng, slot), b, side)
            if ns is not None and f.chance(0.8):
                f.on_top(table_lamp(rng), ns, where="centre")
                _clutter_on(f, ns, int(rng.random() < 0.3 * f.clutter_level))


def _desk_group(f: RoomFurnisher, monitors: int) -> None:
    rng = f.rng
    chair_item = office_chair(rng, Slot.FABRIC_C) if rng.random() < 0.6 else chair(rng, wood_slot(rng), Slot.FABRIC_C)
    d = f.on_wall(desk(rng, wood_slot(rng)), tries=40,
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
    proto = chair(rng, wood_slot(rng), Slot.FABRIC_C if rng.random() < 0.5 else wood_slot(rng))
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
    t = f.free(table(f.rng, "dining", wood_slot(f.rng)), tries=40, then=lambda p: _chairs_around(f, p, 2))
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
                                 Slot.PAINT, legs=False, base=base)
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
        ctx["coffee"] = f.in_front(table(rng, "coffee", wood_slot(rng)), s, rng.uniform(0.35, 0.5))
        return ctx["coffee"] is not None

    variants = ((int(rng.integers(2, 4)), False, front_group), (2, False, front_group), (2, True, front_group),
                (2, True, None))
    for seats, compact, then in variants[min(ctx.get("attempt", 0) // 2, 2):]:
        ctx["sofa"] = f.on_wall(sofa(rng, seats, Slot.FABRIC_A, compact=compact), tries=25, then=then)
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
            f.beside(table(rng, "side", wood_slot(rng)), s, int(rng.choice([-1, 1])))
        _pictures(f, 1, prefer=_segments_facing(f, -s.R[:2, 1]))
    if f.chance(0.85):
        tv = monitor(rng, tv=True)

        def put_tv(p: Placed) -> bool:
            return f.on_top(tv, p, where="centre") is not None

        segs = (_segments_facing(f, s.R[:2, 1]) or None) if s is not None else None
        stand = cabinet(rng, "tv", wood_slot(rng))
        if f.on_wall(stand, segs=segs, tries=30, then=put_tv) is None and f.on_wall(stand, then=put_tv) is None:
            wall_tv = monitor(rng, tv=True, stand=False)
            z = float(rng.uniform(0.9, 1.1))
            if f.on_wall(wall_tv, segs=segs, z=z, gap=0.02, on_floor=False) is None:
                f.on_wall(wall_tv, z=z, gap=0.02, on_floor=False)
    for _ in range(int(rng.integers(0, 3))):
        if f.chance(0.45):
            f.free(sofa(rng, 1, Slot.FABRIC_B, cls="chair"))
    if f.chance(0.6):
        _shelf(f, wood_slot(rng))
    if f.chance(0.5):
        _clutter_on(f, f.on_wall(cabinet(rng, "sideboard", wood_slot(rng))), int(rng.integers(1, 4) * f.clutter_level))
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
            f.in_front(rug(rng, slot=Slot.RUG_B), b, 0.1)
        _pictures(f, 1, prefer=_segments_facing(f, -b.R[:2, 1]))
    if f.chance(0.9):
        f.on_wall(wardrobe(rng, wood_slot(rng)), corner=True, tries=40)
    if f.chance(0.45):
        _desk_group(f, monitors=int(rng.random() < 0.5))
    if f.chance(0.5):
        _clutter_on(f, f.on_wall(cabinet(rng, "dresser", wood_slot(rng))), int(rng.integers(0, 3) * f.clutter_level))
    if f.chance(0.3):
        _shelf(f, wood_slot(rng))
    if f.chance(0.5):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    if f.chance(0.2):
        f.free(sofa(rng, 1, Slot.FABRIC_B, cls="chair"))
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
    vanity = f.on_wall(cabinet(rng, "vanity", Slot.WHITE_PAINT if rng.random() < 0.5 else wood_slot(rng)), tries=40,
                       then=lambda p: f.on_top(sk, p, where="back") is not None)
    for _ in range(int(rng.integers(1, 3) * f.clutter_level)):
        if vanity is not None:
            f.on_top(bottles(rng), vanity)
    if f.chance(0.6):
        f.on_wall(basket(rng), corner=True, gap=0.03, tries=15)
    if f.chance(0.5):
        _pictures(f, 1)
    if f.chance(0.3):
        f.on_wall(cabinet(rng, "tall", Slot.WHITE_PAINT), corner=True)
    if f.chance(0.6):
        f.free(rug(rng, w=rng.uniform(0.5, 0.9), d=rng.uniform(0.4, 0.6), slot=Slot.RUG_B))
    if f.chance(0.25):
        f.on_wall(plant(rng), corner=True)


def _office_anchor(f: RoomFurnisher, ctx: dict) -> None:
    _desk_group(f, monitors=int(f.rng.integers(1, 3)))


def _office_rest(f: RoomFurnisher, ctx: dict) -> None:
    rng = f.rng
    for _ in range(int(rng.integers(1, 3))):
        _shelf(f, wood_slot(rng))
    if f.chance(0.6):
        _clutter_on(f, f.on_wall(cabinet(rng, "filing", wood_slot(rng))), int(rng.integers(0, 2) * f.clutter_level))
    if f.chance(0.7):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    if f.chance(0.5):
        f.on_wall(box_stack(rng), corner=True)
    if f.chance(0.3):
        f.free(sofa(rng, 1, Slot.FABRIC_B, cls="chair"))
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
        _clutter_on(f, f.on_wall(cabinet(rng, "shoe", wood_slot(rng))), int(rng.integers(0, 3) * f.clutter_level))
    if f.chance(0.5):
        f.on_wall(plant(rng), corner=True, gap=0.05)
    if f.chance(0.8):
        x0, y0, x1, y1 = f.inner.bounds
        L, W = max(x1 - x0, y1 - y0), min(x1 - x0, y1 - y0)
        f.free(rug(rng, w=min(L - 0.6, rng.uniform(1.5, 3.5)), d=min(W - 0.3, rng.uniform(0.6, 0.9)), slot=Slot.RUG_B),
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


PROGRAMS: dict[str, tuple[Program, Program]] = {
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
