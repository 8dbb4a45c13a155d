"""The item builders: one function per kind of furniture or object, in its local frame.

Each returns an :class:`~panosuncg.scenes.furniture.parts.Item` whose parts are keyed by
material :class:`~panosuncg.scenes.materials.Slot`; sizes are drawn from the tables of
:mod:`~panosuncg.scenes.furniture.dimensions`, the rest from ``rng``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from panosuncg.scenes.furniture.dimensions import (
    BED,
    BOOK,
    BOWL,
    CABINETS,
    CHAIR_BACK,
    FLOOR_LAMP,
    PENDANT,
    PICTURE,
    PLANTS,
    RUG,
    SCREENS,
    SIZES,
    SOFAS,
    TABLE_LAMP,
    TABLES,
    VASE,
    LampSize,
)
from panosuncg.scenes.furniture.parts import (
    Item,
    board,
    cushion,
    ellipsoid,
    four_legs,
    handle,
    leg,
    rotate_x,
    uniform,
)
from panosuncg.scenes.geom import boxes, concat, cylinder, transform
from panosuncg.scenes.materials import Slot

__all__ = [
    "basket", "bathtub", "bed", "bookshelf", "bottles", "box_stack", "cabinet", "cabinet_box", "chair", "clutter",
    "coat_hooks", "counter", "desk", "floor_lamp", "kitchen_item", "laptop", "monitor", "nightstand", "office_chair",
    "pendant", "pick_slot", "picture", "plant", "pouf", "refrigerator", "rug", "sink", "sofa", "table", "table_lamp",
    "toilet", "wall_clock", "wardrobe", "wood_slot",
]


def wood_slot(rng: np.random.Generator) -> Slot:
    """The scene's light wood (a little more often) or its dark one."""
    return Slot.WOOD_LIGHT if rng.random() < 0.55 else Slot.WOOD_DARK


def pick_slot(rng: np.random.Generator, slots: Sequence[Slot]) -> Slot:
    """One of ``slots``, uniformly."""
    return Slot(str(rng.choice(list(slots))))


def bed(rng, frame_slot: str) -> Item:
    w = float(rng.choice(BED.widths)) + BED.width_extra.draw(rng)
    L = BED.length.draw(rng)
    fh, mh = BED.frame.draw(rng), BED.mattress.draw(rng)
    hb = fh + mh + BED.headboard.draw(rng)
    it = Item("bed")
    it.add(frame_slot, board(-w / 2, -L / 2, 0.07, w / 2, L / 2 - 0.06, fh))
    four_legs(it, frame_slot, w / 2 - 0.05, L / 2 - 0.12, 0.035, 0.0, 0.07)
    it.add(frame_slot, board(-w / 2 - 0.03, L / 2 - 0.06, 0.0, w / 2 + 0.03, L / 2, hb))
    top = fh + mh
    it.add(Slot.BEDDING, board(-w / 2 + 0.02, -L / 2 + 0.02, fh, w / 2 - 0.02, L / 2 - 0.08, top, r=0.04))
    cover = BED.cover.draw(rng)
    it.add(Slot.FABRIC_A, board(-w / 2 - 0.01, -L / 2 + 0.005, fh + 0.06, w / 2 + 0.01, -L / 2 + cover * L, top + 0.03))
    n = 1 if w < 1.3 else 2
    pw = min(0.6, (w - 0.1) / n - 0.04)
    for k in range(n):
        cx = -w / 2 + (k + 0.5) * w / n
        it.add(Slot.BEDDING, cushion(cx - pw / 2, L / 2 - 0.48, top, cx + pw / 2, L / 2 - 0.12, top + uniform(rng, 0.1, 0.16)))
    return it


def nightstand(rng, slot: str) -> Item:
    w, d, h = SIZES["nightstand"].draw(rng)
    it = Item("nightstand").add(slot, board(-w / 2, -d / 2 + 0.015, 0.0, w / 2, d / 2, h - 0.025))
    it.add(slot, board(-w / 2 - 0.01, -d / 2 + 0.005, h - 0.025, w / 2 + 0.01, d / 2, h))
    it.add(Slot.PAINT, board(-w / 2 + 0.02, -d / 2, h * 0.45, w / 2 - 0.02, -d / 2 + 0.015, h - 0.05))
    it.add(Slot.METAL, handle(-0.05, 0.05, -d / 2, 0.02, h * 0.7, h * 0.7 + 0.015))
    return it


def wardrobe(rng, slot: str) -> Item:
    w, d, h = SIZES["wardrobe"].draw(rng)
    it = Item("wardrobe").add(slot, board(-w / 2, -d / 2 + 0.02, 0.0, w / 2, d / 2, h))
    n = max(2, int(round(w / 0.5)))
    front = slot if rng.random() < 0.5 else Slot.PAINT
    for k in range(n):
        x0 = -w / 2 + k * w / n + 0.003
        x1 = -w / 2 + (k + 1) * w / n - 0.003
        it.add(front, board(x0, -d / 2, 0.06, x1, -d / 2 + 0.02, h - 0.02))
        hx = x1 - 0.05 if k % 2 == 0 else x0 + 0.05
        it.add(Slot.METAL, handle(hx - 0.01, hx + 0.01, -d / 2, 0.03, h * 0.45, h * 0.45 + 0.25))
    return it


def bookshelf(rng, slot: str) -> tuple[Item, Item]:
    """A bookshelf and, as a separate item, the books on its shelves."""
    w, d, h = SIZES["bookshelf"].draw(rng)
    s = 0.02
    it = Item("bookshelf")
    it.add(slot, board(-w / 2, -d / 2, 0.0, -w / 2 + s, d / 2, h))
    it.add(slot, board(w / 2 - s, -d / 2, 0.0, w / 2, d / 2, h))
    it.add(slot, board(-w / 2 + s, -d / 2, h - s, w / 2 - s, d / 2, h))
    it.add(slot, board(-w / 2 + s, -d / 2, 0.0, w / 2 - s, d / 2, 0.08))
    it.add(slot, board(-w / 2 + s, d / 2 - 0.01, 0.08, w / 2 - s, d / 2, h - s))
    levels = max(2, int((h - 0.1) / uniform(rng, 0.3, 0.38)))
    zs = np.linspace(0.08, h - s, levels + 1)
    for z in zs[1:-1]:
        it.add(slot, board(-w / 2 + s, -d / 2, z - s, w / 2 - s, d / 2 - 0.01, z))
    lo, hi = [], []
    for a, b in zip(zs[:-1], zs[1:], strict=True):
        cav = b - s - a if b < h - s else b - a
        x = -w / 2 + s + 0.003
        end = w / 2 - s - 0.003
        while True:
            bw = uniform(rng, 0.015, 0.05)
            if rng.random() < 0.12:  # a gap
                x += uniform(rng, 0.05, 0.2)
                continue
            if x + bw > end:
                break
            bh = min(cav - 0.02, uniform(rng, 0.55, 0.92) * cav)
            bd = uniform(rng, 0.14, d - 0.04)
            lo.append((x, d / 2 - 0.012 - bd, a + 0.001))
            hi.append((x + bw, d / 2 - 0.012, a + 0.001 + bh))
            x += bw + uniform(rng, 0.0005, 0.004)
    books = Item("book")
    if lo:
        books.add(Slot.BOOKS, boxes(np.array(lo), np.array(hi)))
    return it, books


def desk(rng, slot: str) -> Item:
    w, d, h = SIZES["desk"].draw(rng)
    it = Item("desk").add(slot, board(-w / 2, -d / 2, h - 0.03, w / 2, d / 2, h))
    if rng.random() < 0.5:
        four_legs(it, Slot.METAL, w / 2 - 0.05, d / 2 - 0.05, 0.02, 0.0, h - 0.03)
    else:
        for sx in (-1, 1):
            it.add(slot, board(sx * w / 2 - (0.025 if sx > 0 else 0), -d / 2 + 0.02, 0.0,
                           sx * w / 2 + (0.025 if sx < 0 else 0), d / 2 - 0.02, h - 0.03))
        it.add(slot, board(-w / 2 + 0.025, d / 2 - 0.04, 0.3, w / 2 - 0.025, d / 2 - 0.02, h - 0.03))
        if rng.random() < 0.6:
            it.add(Slot.PAINT, board(w / 2 - 0.45, -d / 2 + 0.03, 0.0, w / 2 - 0.025, d / 2 - 0.05, h - 0.032))
    return it


def chair(rng, slot: str, seat_slot: str) -> Item:
    w, d, sh = SIZES["chair"].draw(rng)
    bh = CHAIR_BACK.draw(rng)
    it = Item("chair").add(seat_slot, board(-w / 2, -d / 2, sh - 0.05, w / 2, d / 2, sh))
    for sx in (-1, 1):
        for sy in (-1, 1):
            it.add(slot, leg(sx * (w / 2 - 0.025), sy * (d / 2 - 0.025), 0.018, 0.0, sh - 0.05))
        it.add(slot, board(sx * (w / 2 - 0.025) - 0.018, d / 2 - 0.043, sh, sx * (w / 2 - 0.025) + 0.018, d / 2 - 0.007, sh + bh))
    it.add(seat_slot if rng.random() < 0.5 else slot, board(-w / 2 + 0.01, d / 2 - 0.04, sh + bh * 0.45, w / 2 - 0.01, d / 2 - 0.01, sh + bh))
    return it


def office_chair(rng, seat_slot: str) -> Item:
    w, d, sh = SIZES["office_chair"].draw(rng)
    it = Item("chair")
    r = w / 2 + 0.03
    it.add(Slot.DARK_METAL, board(-r, -0.02, 0.03, r, 0.02, 0.07))
    it.add(Slot.DARK_METAL, board(-0.02, -r, 0.03, 0.02, r, 0.07))
    for x, y in ((-r, 0), (r, 0), (0, -r), (0, r)):
        it.add(Slot.DARK_METAL, cylinder((x * 0.93, y * 0.93), 0.0, 0.03, 0.025, sections=8))
    it.add(Slot.METAL, cylinder((0, 0), 0.07, sh - 0.07, 0.025, sections=10))
    it.add(seat_slot, board(-w / 2, -d / 2, sh - 0.07, w / 2, d / 2, sh))
    it.add(Slot.DARK_METAL, board(-0.03, d / 2 - 0.02, sh - 0.05, 0.03, d / 2 + 0.02, sh + 0.2))
    it.add(seat_slot, board(-w / 2 + 0.02, d / 2, sh + 0.12, w / 2 - 0.02, d / 2 + 0.06, sh + uniform(rng, 0.5, 0.65)))
    return it


def sofa(rng, seats: int, slot: str, cls: str = "sofa", compact: bool = False) -> Item:
    """Sofa (or armchair with ``seats=1``); ``compact``: slim arms, narrow seats, low back."""
    size = SOFAS["compact" if compact else "regular"]
    arm, sw = size.arm.draw(rng), size.seat_width.draw(rng)
    w, d = seats * sw + 2 * arm, size.depth.draw(rng)
    sh, bh, ah = size.seat_height.draw(rng), size.back_height.draw(rng), size.arm_height.draw(rng)
    bt, leg_h = size.back_thickness.draw(rng), size.leg_height.draw(rng)
    it = Item(cls)
    it.add(slot, board(-w / 2, -d / 2, leg_h, w / 2, d / 2, sh - 0.12))
    it.add(slot, board(-w / 2, d / 2 - bt, sh - 0.12, w / 2, d / 2, bh))
    for sx in (-1, 1):
        it.add(slot, board(sx * w / 2 - (arm if sx > 0 else 0), -d / 2, sh - 0.12, sx * w / 2 + (arm if sx < 0 else 0), d / 2 - bt, ah))
    for k in range(seats):
        x0 = -w / 2 + arm + k * sw + 0.005
        it.add(slot, cushion(x0, -d / 2 + 0.01, sh - 0.12, x0 + sw - 0.01, d / 2 - bt, sh))
    four_legs(it, Slot.WOOD_DARK, w / 2 - 0.06, d / 2 - 0.06, 0.025, 0.0, leg_h)
    if rng.random() < 0.7:
        for k in range(int(rng.integers(1, seats + 1))):
            x0 = -w / 2 + arm + (k + 0.15) * sw
            it.add(Slot.FABRIC_B, cushion(x0, d / 2 - bt - 0.14, sh, x0 + 0.4, d / 2 - bt - 0.01, sh + 0.38))
    return it


def table(rng, kind: str, slot: str) -> Item:
    w, d, h = TABLES[kind].draw(rng)
    t = uniform(rng, 0.025, 0.05)
    top_slot = slot if rng.random() < 0.75 else (Slot.STONE if kind != "dining" else Slot.WHITE_PAINT)
    it = Item("table").add(top_slot, board(-w / 2, -d / 2, h - t, w / 2, d / 2, h))
    if kind == "side" and rng.random() < 0.5:
        it.add(slot, cylinder((0, 0), 0.0, 0.02, min(w, d) * 0.35))
        it.add(slot, cylinder((0, 0), 0.02, h - t, 0.03, sections=10))
        return it
    lt = uniform(rng, 0.03, 0.05)
    inset = uniform(rng, 0.03, 0.1)
    four_legs(it, slot, w / 2 - inset - lt / 2, d / 2 - inset - lt / 2, lt / 2, 0.0, h - t)
    if kind == "coffee" and rng.random() < 0.5:
        it.add(slot, board(-w / 2 + inset, -d / 2 + inset, 0.12, w / 2 - inset, d / 2 - inset, 0.14))
    return it


def cabinet(rng, kind: str, slot: str) -> Item:
    w, d, h = CABINETS[kind].draw(rng)
    return cabinet_box(rng, w, d, h, slot, drawers=kind in ("dresser", "filing"))


def cabinet_box(rng, w, d, h, slot, drawers=False, legs=None, base=0.0) -> Item:
    legs = (rng.random() < 0.4) if legs is None else legs
    z0 = base + (0.1 if legs else 0.0)
    front = Slot.PAINT if rng.random() < 0.5 else slot
    it = Item("cabinet").add(slot, board(-w / 2, -d / 2 + 0.02, z0, w / 2, d / 2, base + h))
    if legs:
        four_legs(it, Slot.WOOD_DARK, w / 2 - 0.04, d / 2 - 0.05, 0.02, base, z0)
    if drawers:
        n = max(2, int((h - z0 + base) / 0.22))
        zs = np.linspace(z0 + 0.02, base + h - 0.02, n + 1)
        for a, b in zip(zs[:-1], zs[1:], strict=True):
            it.add(front, board(-w / 2 + 0.01, -d / 2, a + 0.003, w / 2 - 0.01, -d / 2 + 0.02, b - 0.003))
            it.add(Slot.METAL, handle(-0.07, 0.07, -d / 2, 0.025, (a + b) / 2 - 0.008, (a + b) / 2 + 0.008))
    else:
        n = max(1, int(round(w / 0.5)))
        for k in range(n):
            x0, x1 = -w / 2 + k * w / n + 0.004, -w / 2 + (k + 1) * w / n - 0.004
            it.add(front, board(x0, -d / 2, z0 + 0.02, x1, -d / 2 + 0.02, base + h - 0.02))
            hx = x1 - 0.04 if k % 2 == 0 else x0 + 0.04
            zc = base + h - 0.12 if base > 0 or h < 1.2 else z0 + h * 0.45
            it.add(Slot.METAL, handle(hx - 0.008, hx + 0.008, -d / 2, 0.025, zc - 0.06, zc + 0.06))
    return it


def counter(rng, length: float, with_cooktop: bool) -> Item:
    d, h = 0.6, uniform(rng, 0.88, 0.92)
    body = Slot.PAINT if rng.random() < 0.6 else Slot.WOOD_LIGHT
    it = Item("counter")
    it.add(Slot.DARK_METAL, board(-length / 2, -d / 2 + 0.07, 0.0, length / 2, d / 2, 0.1))
    it.add(body, board(-length / 2, -d / 2 + 0.02, 0.1, length / 2, d / 2, h - 0.04))
    n = max(1, int(round(length / 0.6)))
    for k in range(n):
        x0, x1 = -length / 2 + k * length / n + 0.003, -length / 2 + (k + 1) * length / n - 0.003
        it.add(body, board(x0, -d / 2, 0.11, x1, -d / 2 + 0.02, h - 0.06))
        it.add(Slot.METAL, handle((x0 + x1) / 2 - 0.08, (x0 + x1) / 2 + 0.08, -d / 2, 0.025, h - 0.14, h - 0.12))
    it.add(Slot.STONE, board(-length / 2, -d / 2 - 0.02, h - 0.04, length / 2, d / 2, h))
    if with_cooktop:
        it.add(Slot.SCREEN, board(length / 2 - 0.56, -d / 2 + 0.06, h - 0.01, length / 2 - 0.06, d / 2 - 0.06, h + 0.002))
    return it


def sink(rng, width: float) -> Item:
    w, d = min(width, uniform(rng, 0.45, 0.6)), uniform(rng, 0.36, 0.44)
    basin = Slot.METAL if rng.random() < 0.5 else Slot.CERAMIC
    it = Item("sink").add(basin, board(-w / 2, -d / 2, 0.0, w / 2, d / 2 - 0.08, uniform(rng, 0.02, 0.15)))
    it.add(Slot.METAL, cylinder((0, d / 2 - 0.04), 0.0, 0.25, 0.018, sections=10))
    it.add(Slot.METAL, board(-0.012, d / 2 - 0.2, 0.22, 0.012, d / 2 - 0.03, 0.25))
    return it


def refrigerator(rng) -> Item:
    w, d, h = SIZES["refrigerator"].draw(rng)
    slot = Slot.PLASTIC_WHITE if rng.random() < 0.6 else Slot.METAL
    it = Item("refrigerator").add(slot, board(-w / 2, -d / 2 + 0.04, 0.0, w / 2, d / 2, h))
    split = h * uniform(rng, 0.3, 0.4)
    it.add(slot, board(-w / 2 + 0.003, -d / 2, 0.02, w / 2 - 0.003, -d / 2 + 0.04, split - 0.004))
    it.add(slot, board(-w / 2 + 0.003, -d / 2, split + 0.004, w / 2 - 0.003, -d / 2 + 0.04, h - 0.003))
    for z0, z1 in ((split - 0.3, split - 0.05), (split + 0.1, split + 0.6)):
        it.add(Slot.DARK_METAL, handle(w / 2 - 0.07, w / 2 - 0.05, -d / 2, 0.035, z0, z1))
    return it


def toilet(rng) -> Item:
    w = uniform(rng, 0.36, 0.42)
    it = Item("toilet").add(Slot.CERAMIC, board(-0.12, -0.1, 0.0, 0.12, 0.2, 0.36))
    it.add(Slot.CERAMIC, cylinder((0, -0.1), 0.26, 0.4, w / 2, w / 2 * 1.05, sections=20, scale_y=1.35))
    it.add(Slot.WHITE_PAINT, cylinder((0, -0.1), 0.4, 0.42, w / 2 * 1.02, sections=20, scale_y=1.35))
    it.add(Slot.CERAMIC, board(-w / 2 - 0.01, 0.18, 0.36, w / 2 + 0.01, 0.36, uniform(rng, 0.72, 0.82)))
    return it


def bathtub(rng) -> Item:
    w, d, h = SIZES["bathtub"].draw(rng)
    t = 0.07
    it = Item("bathtub").add(Slot.CERAMIC, board(-w / 2, -d / 2, 0.0, w / 2, d / 2, 0.12))
    it.add(Slot.CERAMIC, board(-w / 2, -d / 2, 0.12, w / 2, -d / 2 + t, h))
    it.add(Slot.CERAMIC, board(-w / 2, d / 2 - t, 0.12, w / 2, d / 2, h))
    it.add(Slot.CERAMIC, board(-w / 2, -d / 2 + t, 0.12, -w / 2 + t, d / 2 - t, h))
    it.add(Slot.CERAMIC, board(w / 2 - t, -d / 2 + t, 0.12, w / 2, d / 2 - t, h))
    it.add(Slot.METAL, cylinder((w / 2 - t / 2, 0.0), h, h + 0.2, 0.015, sections=8))
    it.add(Slot.METAL, board(w / 2 - 0.2, -0.012, h + 0.17, w / 2 - t / 2, 0.012, h + 0.2))
    return it


def monitor(rng, tv: bool = False, stand: bool = True) -> Item:
    """A computer monitor or a TV on a foot (``stand``) or for the wall."""
    size = SCREENS["tv" if tv else "monitor"]
    w = size.width.draw(rng)
    h, t = w * size.aspect.draw(rng), size.thickness
    lift = size.lift.draw(rng) if stand else 0.0
    it = Item("tv" if tv else "monitor")
    if stand:
        it.add(Slot.DARK_METAL, board(-0.12 if not tv else -w * 0.3, -0.08, 0.0, 0.12 if not tv else w * 0.3, 0.08, 0.012))
        it.add(Slot.DARK_METAL, board(-0.02, 0.0, 0.012, 0.02, 0.03, lift + 0.05))
    it.add(Slot.DARK_METAL, board(-w / 2, -t / 2, lift, w / 2, t / 2, lift + h))
    it.add(Slot.SCREEN, board(-w / 2 + 0.012, -t / 2 - 0.002, lift + 0.012, w / 2 - 0.012, -t / 2, lift + h - 0.012))
    return it


def picture(rng, art_slot: str) -> Item:
    w, h = PICTURE.width.draw(rng), PICTURE.height.draw(rng)
    fw, fd = PICTURE.frame.draw(rng), PICTURE.frame_depth
    frame = pick_slot(rng, [Slot.WOOD_DARK, Slot.WOOD_LIGHT, Slot.WHITE_PAINT, Slot.DARK_METAL])
    it = Item("picture")
    it.add(frame, board(-w / 2, -fd / 2, 0.0, -w / 2 + fw, fd / 2, h))
    it.add(frame, board(w / 2 - fw, -fd / 2, 0.0, w / 2, fd / 2, h))
    it.add(frame, board(-w / 2 + fw, -fd / 2, 0.0, w / 2 - fw, fd / 2, fw))
    it.add(frame, board(-w / 2 + fw, -fd / 2, h - fw, w / 2 - fw, fd / 2, h))
    it.add(art_slot, board(-w / 2 + fw, -fd / 2 + 0.01, fw, w / 2 - fw, fd / 2, h - fw))
    return it


def rug(rng, w=None, d=None, slot=Slot.RUG_A) -> Item:
    w = RUG.width.draw(rng) if w is None else w
    d = RUG.depth.draw(rng) if d is None else d
    return Item("rug").add(slot, board(-w / 2, -d / 2, 0.0005, w / 2, d / 2, 0.009))


def plant(rng, small: bool = False) -> Item:
    size = PLANTS["small" if small else "floor"]
    r = size.pot_radius.draw(rng)
    ph = r * size.pot_height.draw(rng)
    it = Item("plant").add(Slot.POT, cylinder((0, 0), 0.0, ph, r * 0.85, r, sections=16))
    it.add(Slot.SOIL, cylinder((0, 0), ph, ph + 0.005, r * 0.92, sections=16))
    height = size.foliage_height.draw(rng)
    spread = r * size.spread.draw(rng)
    k = int(rng.integers(3, 7))
    for _ in range(k):
        cz = ph + uniform(rng, 0.25, 1.0) * height
        rad = uniform(rng, 0.5, 1.0) * spread
        ctr = (uniform(rng, -0.4, 0.4) * spread, uniform(rng, -0.4, 0.4) * spread, cz)
        it.add(Slot.LEAVES, ellipsoid(ctr, (rad, rad * uniform(rng, 0.7, 1.0), min(rad * 1.2, height * 0.6)), subdivisions=2))
    it.add(Slot.LEAVES, cylinder((0, 0), ph, ph + height * 0.6, 0.012, sections=6))
    return it


def box_stack(rng) -> Item:
    it, z = Item("box"), 0.0
    w, d = uniform(rng, 0.35, 0.65), uniform(rng, 0.3, 0.55)
    for _ in range(int(rng.integers(1, 4))):
        h = uniform(rng, 0.2, 0.45)
        ox, oy = uniform(rng, -0.03, 0.03), uniform(rng, -0.03, 0.03)
        it.add(Slot.CARDBOARD, board(-w / 2 + ox, -d / 2 + oy, z, w / 2 + ox, d / 2 + oy, z + h))
        it.add(Slot.CARDBOARD, board(-w / 2 + ox - 0.002, -0.03 + oy, z + h, w / 2 + ox + 0.002, 0.03 + oy, z + h + 0.002))
        z += h + 0.003
        w, d = w * uniform(rng, 0.7, 1.0), d * uniform(rng, 0.7, 1.0)
    return it


def clutter(rng) -> Item:
    """A small object for table tops and counters: vase, bowl, cups or a stack of books."""
    kind = int(rng.integers(4))
    if kind == 0:
        r, h = VASE.radius.draw(rng), VASE.height.draw(rng)
        slot = pick_slot(rng, [Slot.CERAMIC, Slot.POT, Slot.PAINT])
        return Item("clutter").add(slot, cylinder((0, 0), 0.0, h, r, r * VASE.taper.draw(rng), sections=14))
    if kind == 1:
        r = BOWL.radius.draw(rng)
        slot = pick_slot(rng, [Slot.CERAMIC, Slot.POT])
        foot = r * BOWL.taper.draw(rng)
        return Item("clutter").add(slot, cylinder((0, 0), 0.0, BOWL.height.draw(rng), foot, r, sections=18))
    if kind == 2:
        it = Item("clutter")
        for k in range(int(rng.integers(1, 4))):
            it.add(Slot.CERAMIC, cylinder((k * 0.11, uniform(rng, -0.02, 0.02)), 0.0, 0.095, 0.04, sections=12))
        return it
    it, z = Item("book"), 0.0
    for _ in range(int(rng.integers(1, 5))):
        w, d, h = BOOK.draw(rng)
        ox = uniform(rng, -0.02, 0.02)
        it.add(Slot.BOOKS, board(-w / 2 + ox, -d / 2, z, w / 2 + ox, d / 2, z + h))
        z += h + 0.001
    return it


def pendant(rng, ceiling: float, bottom: float) -> Item:
    """A ceiling pendant: canopy, cord and shade with its bulb, hanging down to ``bottom`` (m)."""
    r, sh = PENDANT.shade_radius.draw(rng), PENDANT.shade_height.draw(rng)
    top = ceiling - 0.002
    it = Item("lamp").add(Slot.DARK_METAL, cylinder((0, 0), top - 0.025, top, PENDANT.base_radius.draw(rng), sections=16))
    it.add(Slot.DARK_METAL, cylinder((0, 0), bottom + sh, top - 0.025, 0.005, sections=6))
    slot = Slot.LAMPSHADE if rng.random() < 0.5 else pick_slot(rng, [Slot.METAL, Slot.DARK_METAL, Slot.WHITE_PAINT])
    it.add(slot, cylinder((0, 0), bottom, bottom + sh, r, r * PENDANT.taper.draw(rng), sections=24))
    it.add(Slot.CERAMIC, ellipsoid((0, 0, bottom + sh * 0.35), (0.045, 0.045, 0.06), subdivisions=2))
    return it


def kitchen_item(rng) -> Item:
    """Worktop things: a kettle, storage jars, a cutting board or a fruit bowl."""
    kind = int(rng.integers(4))
    it = Item("clutter")
    if kind == 0:
        r = uniform(rng, 0.07, 0.09)
        slot = pick_slot(rng, [Slot.METAL, Slot.PLASTIC_WHITE, Slot.DARK_METAL])
        it.add(slot, cylinder((0, 0), 0.0, 0.2, r, r * 0.8, sections=20))
        it.add(slot, cylinder((0, 0), 0.2, 0.22, r * 0.5, r * 0.45, sections=16))
        it.add(Slot.DARK_METAL, board(-0.012, r * 0.8, 0.05, 0.012, r * 0.8 + 0.06, 0.18))
        it.add(slot, cylinder((-r - 0.02, 0), 0.08, 0.16, 0.012, 0.01, sections=8))
    elif kind == 1:
        for k in range(int(rng.integers(2, 4))):
            h = uniform(rng, 0.12, 0.22)
            it.add(Slot.CERAMIC, cylinder((k * 0.12, 0), 0.0, h, 0.05, sections=16))
            it.add(Slot.WOOD_LIGHT, cylinder((k * 0.12, 0), h, h + 0.025, 0.052, sections=16))
    elif kind == 2:
        w, d = uniform(rng, 0.3, 0.45), uniform(rng, 0.2, 0.3)
        it.add(Slot.WOOD_LIGHT, board(-w / 2, -d / 2, 0.0, w / 2, d / 2, 0.02, r=0.004))
    else:
        r = uniform(rng, 0.12, 0.16)
        it.add(Slot.CERAMIC, cylinder((0, 0), 0.0, 0.08, r * 0.55, r, sections=24))
        for _ in range(int(rng.integers(3, 6))):
            a, q = uniform(rng, 0, 2 * np.pi), uniform(rng, 0.0, 0.5) * r
            fr = uniform(rng, 0.03, 0.04)
            it.add(pick_slot(rng, [Slot.LEAVES, Slot.POT]), ellipsoid((q * np.cos(a), q * np.sin(a), 0.08 + fr * 0.6), (fr, fr, fr)))
    return it


def bottles(rng) -> Item:
    """Toiletries: a few bottles with caps."""
    it = Item("clutter")
    for k in range(int(rng.integers(2, 5))):
        r, h = uniform(rng, 0.025, 0.04), uniform(rng, 0.1, 0.2)
        x = k * 0.09
        it.add(pick_slot(rng, [Slot.PLASTIC_WHITE, Slot.CERAMIC, Slot.PAINT]), cylinder((x, 0), 0.0, h, r, sections=14))
        it.add(Slot.DARK_METAL if rng.random() < 0.5 else Slot.METAL, cylinder((x, 0), h, h + 0.03, r * 0.45, sections=10))
    return it


def basket(rng) -> Item:
    """A laundry or storage basket (a tapered tub with a rim)."""
    r, h = uniform(rng, 0.17, 0.26), uniform(rng, 0.25, 0.5)
    slot = pick_slot(rng, [Slot.FABRIC_B, Slot.CARDBOARD, Slot.WOOD_LIGHT])
    it = Item("box").add(slot, cylinder((0, 0), 0.0, h, r * 0.85, r, sections=24))
    it.add(slot, cylinder((0, 0), h, h + 0.02, r * 1.03, sections=24))
    return it


def pouf(rng) -> Item:
    """A footstool cushion on the floor (seating: class chair)."""
    w, h = uniform(rng, 0.4, 0.6), uniform(rng, 0.3, 0.42)
    return Item("chair").add(Slot.FABRIC_B, cushion(-w / 2, -w / 2, 0.0, w / 2, w / 2, h, sections=3))


def wall_clock(rng) -> Item:
    """A round clock for the wall (its face towards local -y), with hands."""
    r = uniform(rng, 0.13, 0.2)
    it = Item("clutter").add(pick_slot(rng, [Slot.DARK_METAL, Slot.WOOD_DARK, Slot.WHITE_PAINT]),
                             rotate_x(cylinder((0, 0), -0.02, 0.02, r, sections=32), np.pi / 2))
    it.add(Slot.PLASTIC_WHITE, rotate_x(cylinder((0, 0), -0.026, -0.02, r * 0.9, sections=32), np.pi / 2))
    it.add(Slot.DARK_METAL, board(-0.004, -0.032, -0.004, 0.004, -0.026, r * 0.7, r=0.001))
    it.add(Slot.DARK_METAL, board(-0.004, -0.032, -0.004, r * 0.5, -0.026, 0.004, r=0.001))
    return it


def coat_hooks(rng) -> Item:
    """A wall board with hooks (its front towards local -y)."""
    w = uniform(rng, 0.5, 1.0)
    slot = wood_slot(rng) if rng.random() < 0.7 else Slot.WHITE_PAINT
    it = Item("clutter").add(slot, board(-w / 2, -0.022, 0.0, w / 2, 0.0, 0.1, r=0.004))
    n = int(rng.integers(3, 6))
    for x in np.linspace(-w / 2 + 0.08, w / 2 - 0.08, n):
        it.add(Slot.METAL, board(x - 0.008, -0.07, 0.04, x + 0.008, -0.022, 0.056, r=0.003))
        it.add(Slot.METAL, board(x - 0.008, -0.07, 0.056, x + 0.008, -0.055, 0.09, r=0.003))
    return it


def laptop(rng) -> Item:
    """An open laptop: base and a screen lid leaning back."""
    w, d = uniform(rng, 0.3, 0.36), uniform(rng, 0.21, 0.25)
    it = Item("clutter").add(Slot.DARK_METAL, board(-w / 2, -d / 2, 0.0, w / 2, d / 2, 0.018, r=0.004))
    lid = concat([board(-w / 2, -0.004, 0.0, w / 2, 0.004, d, r=0.002)])
    scr = board(-w / 2 + 0.015, -0.006, 0.015, w / 2 - 0.015, -0.004, d - 0.015, r=0.0)
    tilt = -0.3
    for slot, m in ((Slot.DARK_METAL, lid), (Slot.SCREEN, scr)):
        it.add(slot, transform(rotate_x(m, tilt), np.eye(3), (0.0, d / 2 - 0.01, 0.018)))
    return it


def _shade(it: Item, rng, size: LampSize, r: float, ph: float, sections: int) -> Item:
    return it.add(Slot.LAMPSHADE, cylinder((0, 0), ph, ph + size.shade_height.draw(rng), r, r * size.taper.draw(rng),
                                           sections=sections))


def table_lamp(rng) -> Item:
    r, ph = TABLE_LAMP.shade_radius.draw(rng), TABLE_LAMP.pole.draw(rng)
    base = pick_slot(rng, [Slot.METAL, Slot.CERAMIC, Slot.DARK_METAL])
    it = Item("lamp").add(base, cylinder((0, 0), 0.0, 0.025, TABLE_LAMP.base_radius.draw(rng), sections=14))
    it.add(base, cylinder((0, 0), 0.025, ph, 0.012, sections=8))
    return _shade(it, rng, TABLE_LAMP, r, ph, 18)


def floor_lamp(rng) -> Item:
    r, ph = FLOOR_LAMP.shade_radius.draw(rng), FLOOR_LAMP.pole.draw(rng)
    it = Item("lamp").add(Slot.DARK_METAL, cylinder((0, 0), 0.0, 0.03, FLOOR_LAMP.base_radius.draw(rng), sections=16))
    it.add(Slot.METAL, cylinder((0, 0), 0.03, ph, 0.013, sections=8))
    return _shade(it, rng, FLOOR_LAMP, r, ph, 20)


