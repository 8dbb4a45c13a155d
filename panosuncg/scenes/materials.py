"""Procedural, seamlessly tiling textures and per-scene physically based materials.

Every texture is a uint8 sRGB array [n, n, 3] built with vectorised numpy from a
``numpy.random.Generator``: periodic fractal noise (filtered white noise in the
Fourier domain, so it tiles) shaped into wood, parquet, tiles, carpet, plaster,
wallpaper, fabric, metal, stone, leaves, cardboard, book spines, paintings and the
view outside the windows. A :class:`Material` maps it onto meshes at
``texture_size_m`` metres per UV unit.

A material slot is a :class:`Slot` (what the layout and the furniture ask for, each with
its :class:`SlotSpec`: family, texture size, tone) or any other string, which resolves to a
:class:`Family` (:func:`slot_family`) by a numbered prefix (``"wall_3"``), a keyword in the
name (``"chair_leg_metal"`` -> metal), then by the object's class, then to painted plastic,
so a new slot never fails. Each family has a texture recipe (:data:`RECIPES`) and a physical finish
(:data:`FINISH`): diffuse fabrics, rough dielectric coats with highlights for
paint, varnish, plastic, glaze and picture glass, conductors for metal fittings,
with seeded roughness.
"""

from __future__ import annotations

import colorsys
import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

__all__ = [
    "CLASS_FAMILY", "FINISH", "FLOOR_BY_ROOM", "KEYWORDS", "METALS", "PREFIXES", "RECIPES", "SLOT_SPECS", "WOODS",
    "Family", "Material", "MaterialLibrary", "Slot", "SlotSpec", "book_spines", "cardboard", "carpet", "fabric",
    "floor_slot", "hsv", "leaves", "metal", "noise", "outside_view", "painting", "patterned_rug", "planks", "plaster",
    "slot_family", "slot_spec", "stone", "tiles", "wall_slot", "wallpaper", "wood",
]


@dataclass
class Material:
    """A surface description, renderer-agnostic.

    Attributes:
        name: unique within the scene.
        kind: "diffuse", "roughplastic" (diffuse base under a rough dielectric coat: a
            specular highlight of Fresnel strength) or "roughconductor" (metal).
        color: mean sRGB colour in [0, 1] (used where a texture cannot be).
        texture: uint8 sRGB [h, w, 3] albedo, tiling, or None for the flat ``color``.
        roughness: GGX alpha for the glossy kinds.
        texture_size_m: metres covered by one texture repeat (1 UV unit).
        ior: refractive index of a roughplastic coat (1.5 glass and varnish, 1.45-1.6 paints).
        conductor: Mitsuba's name of a roughconductor's metal ("Al", "Cr", "Cu", "Au", "Ag");
            the texture multiplies its reflectance.
        family: the :class:`Family` the slot resolved to.
    """

    name: str
    kind: str
    color: tuple[float, float, float]
    texture: np.ndarray | None = field(default=None, repr=False)
    roughness: float = 0.5
    texture_size_m: float = 1.0
    ior: float = 1.5
    conductor: str = "Al"
    family: str = ""


# ----------------------------------------------------------------------------- noise

def noise(rng: np.random.Generator, n: int, beta: float = 2.0, stretch: tuple[float, float] = (1.0, 1.0)) -> np.ndarray:
    """Periodic fractal noise float32 [n, n], zero mean, unit std.

    ``beta`` is the spectral exponent (0 white, 2 cloudy, 3+ smooth); ``stretch``
    (sx, sy) > 1 elongates features along that image axis (x = columns = u).
    """
    w = rng.standard_normal((n, n), dtype=np.float32)
    out = np.fft.irfft2(np.fft.rfft2(w) * _spectrum(n, float(beta), tuple(stretch)), s=(n, n))
    out -= out.mean()
    out /= out.std() + 1e-12
    return out.astype(np.float32, copy=False)


@functools.lru_cache(maxsize=64)
def _spectrum(n: int, beta: float, stretch: tuple[float, float]) -> np.ndarray:
    fy = np.fft.fftfreq(n)[:, None] * n * stretch[1]
    fx = np.fft.rfftfreq(n)[None, :] * n * stretch[0]
    k = np.hypot(fx, fy)
    k[0, 0] = 1.0
    amp = k ** (-beta / 2)
    amp[0, 0] = 0.0
    amp.setflags(write=False)
    return amp.astype(np.float32)


def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Normalised pixel-centre coordinates (x along columns, y along rows) in [0, 1)."""
    c = (np.arange(n) + 0.5) / n
    return c[None, :].repeat(n, 0), c[:, None].repeat(n, 1)


def _lerp(a, b, t) -> np.ndarray:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a + (b - a) * np.asarray(t)[..., None]


def _to_u8(img: np.ndarray) -> np.ndarray:
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def hsv(h: float, s: float, v: float) -> tuple[float, float, float]:
    return colorsys.hsv_to_rgb(h % 1.0, float(np.clip(s, 0, 1)), float(np.clip(v, 0, 1)))


def _jitter(rng, rgb, amount: float = 0.06):
    return np.clip(np.asarray(rgb) * (1 + rng.uniform(-amount, amount, 3)), 0, 1)


# ----------------------------------------------------------------------------- textures

def wood(rng, n, base, dark=None) -> np.ndarray:
    """Wood with growth rings and fine grain running along u."""
    base = np.asarray(base)
    dark = base * 0.55 if dark is None else np.asarray(dark)
    _, y = _grid(n)
    low = noise(rng, n, 3.0, (5.0, 1.0))
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (rng.integers(5, 11) * y + 0.35 * low))
    grain = noise(rng, n, 1.2, (10.0, 1.0))
    t = np.clip(0.55 * rings**3 + 0.15 * grain + 0.2, 0, 1)
    img = _lerp(base, dark, t) * (1 + 0.04 * noise(rng, n, 0.5))[..., None]
    return _to_u8(img)


def planks(rng, n, base, dark=None, rows: int | None = None, seams: float = 0.55) -> np.ndarray:
    """Wooden floor planks (parquet strips): per-plank tone and grain offset, dark seams."""
    base = np.asarray(base)
    rows = rows or int(rng.integers(4, 9))
    pw = n // rows
    length = n // int(rng.integers(1, 3))
    w = wood(rng, n, base, dark).astype(np.float64) / 255.0
    r = np.arange(n)[:, None].repeat(n, 1)
    c = np.arange(n)[None, :].repeat(n, 0)
    row = r // pw
    offs = rng.integers(0, n, rows + 1)
    cc = (c + offs[row]) % n
    seg = cc // length
    pid = row * 8 + seg
    tone = rng.uniform(0.82, 1.12, rows * 8 + 8)[pid]
    shift = rng.integers(0, n, rows * 8 + 8)[pid]
    img = w[(r + shift) % n, c] * tone[..., None]
    seam = ((r % pw) == 0) | ((cc % length) == 0)
    img[seam] *= seams
    return _to_u8(img)


def tiles(rng, n, base, grout=(0.75, 0.75, 0.72), count: int | None = None, checker=None) -> np.ndarray:
    """Square tiles with grout lines, per-tile tone jitter and faint surface noise."""
    count = count or int(rng.integers(2, 5))
    tp = n // count
    r = np.arange(n)[:, None].repeat(n, 1)
    c = np.arange(n)[None, :].repeat(n, 0)
    ti, tj = r // tp, c // tp
    tone = rng.uniform(0.92, 1.06, (count + 1, count + 1))[ti, tj]
    col = np.broadcast_to(np.asarray(base, dtype=np.float64), (n, n, 3)).copy()
    if checker is not None:
        col[((ti + tj) % 2) == 1] = checker
    img = col * (tone * (1 + 0.03 * noise(rng, n, 1.5)))[..., None]
    g = max(1, n // 128)
    img[((r % tp) < g) | ((c % tp) < g)] = grout
    return _to_u8(img)


def carpet(rng, n, base) -> np.ndarray:
    img = np.asarray(base) * (1 + 0.16 * noise(rng, n, 0.2) + 0.08 * noise(rng, n, 2.5))[..., None]
    return _to_u8(img)


def plaster(rng, n, base) -> np.ndarray:
    """Painted plaster: a soft stucco mottle (enough texture for photometric matching)."""
    img = np.asarray(base, dtype=np.float32) * (1 + 0.07 * noise(rng, n, 1.8))[..., None]
    return _to_u8(img)


def wallpaper(rng, n, base, accent) -> np.ndarray:
    """Stripes or a diamond/dot motif in two colours over a plaster-like ground."""
    x, y = _grid(n)
    m = int(rng.integers(3, 9))
    style = int(rng.integers(3))
    if style == 0:
        t = (np.sin(2 * np.pi * m * x) > rng.uniform(-0.3, 0.5)).astype(float)
    elif style == 1:
        d = np.abs((m * x) % 1 - 0.5) + np.abs((m * y) % 1 - 0.5)
        t = np.clip((0.28 - d) * 20, 0, 1)
    else:
        d = np.hypot((m * x) % 1 - 0.5, (m * y) % 1 - 0.5)
        t = np.clip((0.18 - d) * 25, 0, 1)
    img = _lerp(base, accent, 0.45 * t) * (1 + 0.03 * noise(rng, n, 2.0))[..., None]
    return _to_u8(img)


def fabric(rng, n, base) -> np.ndarray:
    x, y = _grid(n)
    threads = n // 4
    weave = 0.5 + 0.5 * np.sin(2 * np.pi * threads * x) * np.sin(2 * np.pi * threads * y)
    img = np.asarray(base) * (0.9 + 0.14 * weave + 0.06 * noise(rng, n, 1.5) + 0.04 * noise(rng, n, 0.3))[..., None]
    return _to_u8(img)


def patterned_rug(rng, n, base, accent) -> np.ndarray:
    """Carpet pile with a geometric motif (rug tiles repeat every texture_size_m)."""
    x, y = _grid(n)
    m = int(rng.integers(1, 4))
    d = np.maximum(np.abs((m * x) % 1 - 0.5), np.abs((m * y) % 1 - 0.5))
    band = ((d > 0.38) & (d < 0.45)) | (np.abs((m * x) % 1 - 0.5) + np.abs((m * y) % 1 - 0.5) < 0.2)
    img = _lerp(base, accent, band.astype(float))
    img *= (1 + 0.14 * noise(rng, n, 0.2) + 0.05 * noise(rng, n, 2.0))[..., None]
    return _to_u8(img)


def metal(rng, n, base) -> np.ndarray:
    img = np.asarray(base) * (1 + 0.06 * noise(rng, n, 1.0, (30.0, 1.0)) + 0.02 * noise(rng, n, 2.0))[..., None]
    return _to_u8(img)


def stone(rng, n, base, vein) -> np.ndarray:
    """Marble-like veins (or speckled granite) for worktops."""
    x, _ = _grid(n)
    if rng.random() < 0.5:
        t = np.abs(np.sin(2 * np.pi * (2 * x + 0.9 * noise(rng, n, 3.0)))) ** 0.25
        img = _lerp(vein, base, t)
    else:
        s = noise(rng, n, 0.2)
        img = _lerp(base, vein, np.clip(s - 1.2, 0, 1) * 1.5)
    img *= (1 + 0.03 * noise(rng, n, 2.0))[..., None]
    return _to_u8(img)


def leaves(rng, n, base) -> np.ndarray:
    t = noise(rng, n, 1.2)
    img = _lerp(np.asarray(base) * 0.55, np.asarray(base) * 1.2, 1 / (1 + np.exp(-1.5 * t)))
    return _to_u8(img)


def cardboard(rng, n, base) -> np.ndarray:
    _, y = _grid(n)
    flutes = 0.5 + 0.5 * np.sin(2 * np.pi * 48 * y)
    img = np.asarray(base) * (0.95 + 0.05 * flutes + 0.06 * noise(rng, n, 1.8))[..., None]
    return _to_u8(img)


def book_spines(rng, n, colors: np.ndarray) -> np.ndarray:
    """Vertical bands of book-cover colours with light title bands."""
    edges = np.sort(rng.choice(np.arange(1, n), size=min(n // 6, 24), replace=False))
    band = np.searchsorted(edges, np.arange(n), side="right")
    cols = colors[rng.integers(0, len(colors), len(edges) + 1)] * rng.uniform(0.7, 1.1, (len(edges) + 1, 1))
    img = np.broadcast_to(cols[band][None], (n, n, 3)).copy()
    r = np.arange(n)[:, None]
    title = ((r > 0.2 * n) & (r < 0.27 * n)) | ((r > 0.7 * n) & (r < 0.73 * n))
    img = np.where(title[..., None], 0.5 * img + 0.45, img)
    img[:, np.r_[edges, 0]] *= 0.5
    img *= (1 + 0.04 * noise(rng, n, 1.0))[..., None]
    return _to_u8(img)


def painting(rng, n, colors: np.ndarray) -> np.ndarray:
    """An abstract painting: smooth noise through a few colours, with brush texture."""
    t = noise(rng, n, 3.6)
    t = (t - t.min()) / (t.max() - t.min() + 1e-12) * (len(colors) - 1)
    i = np.clip(t.astype(int), 0, len(colors) - 2)
    img = colors[i] + (colors[i + 1] - colors[i]) * (t - i)[..., None]
    img *= (1 + 0.05 * noise(rng, n, 0.8, (6.0, 1.0)))[..., None]
    return _to_u8(img)


def outside_view(rng, n) -> np.ndarray:
    """What the windows show: sky, a skyline with lit windows, trees and ground.

    Rows map to height (row 0 = 4 m above the floor, last row = the floor level), for a
    texture mapped with ``texture_size_m = 4`` on vertical panels.
    """
    x, y = _grid(n)
    zt = 1.0 - y  # 0 bottom .. 1 top (z / 4 m)
    sky_top, sky_low = np.array(hsv(0.58, 0.45, 0.95)), np.array(hsv(0.56, 0.15, 1.0))
    img = _lerp(sky_low, sky_top, np.clip((zt - 0.3) / 0.7, 0, 1))
    img *= (1 + 0.03 * noise(rng, n, 3.0, (4.0, 1.0)))[..., None]
    nb = int(rng.integers(5, 12))
    edges = np.sort(rng.choice(np.arange(1, n), size=nb, replace=False))
    bid = np.searchsorted(edges, np.arange(n), side="right") % nb
    height = rng.uniform(0.35, 0.62, nb)[bid][None, :]
    bcol = np.array([hsv(rng.uniform(0, 1), rng.uniform(0.02, 0.18), rng.uniform(0.45, 0.85)) for _ in range(nb)])[bid]
    building = zt < height
    grid_w = ((x * n) % 6 < 3) & ((y * n) % 8 < 4)
    bimg = np.broadcast_to(bcol[None], (n, n, 3)) * np.where(grid_w, 0.8, 1.0)[..., None]
    img = np.where(building[..., None], bimg, img)
    trees = zt < 0.3 + 0.04 * noise(rng, n, 2.5, (1.0, 8.0))
    img = np.where(trees[..., None], _lerp(np.array(hsv(0.3, 0.5, 0.35)), np.array(hsv(0.25, 0.55, 0.6)),
                                           np.clip(0.5 + 0.3 * noise(rng, n, 1.0), 0, 1)), img)
    img = np.where((zt < 0.2)[..., None], np.array(hsv(0.1, 0.1, 0.55)) * (1 + 0.05 * noise(rng, n, 1.0))[..., None], img)
    return _to_u8(img)


# ----------------------------------------------------------------------------- palettes

WOODS = [  # sRGB base tones: birch, oak, ash, cherry, teak, walnut, wenge
    (0.86, 0.72, 0.53), (0.76, 0.58, 0.38), (0.82, 0.74, 0.62), (0.62, 0.34, 0.22),
    (0.62, 0.43, 0.25), (0.42, 0.28, 0.18), (0.30, 0.21, 0.15),
]

FLOOR_BY_ROOM = {
    "living_room": ("planks", "planks", "carpet", "tiles"),
    "bedroom": ("planks", "carpet", "carpet", "planks"),
    "kitchen": ("tiles", "tiles", "planks"),
    "bathroom": ("tiles",),
    "office": ("planks", "carpet", "tiles"),
    "corridor": ("planks", "tiles"),
}


class Family(StrEnum):
    """What a material slot is made of; decides its texture recipe and physical finish."""

    WALL = "wall"
    FLOOR = "floor"
    CEILING = "ceiling"
    EXTERIOR = "exterior"
    WOOD = "wood"
    PAINT = "paint"
    FABRIC = "fabric"
    BEDDING = "bedding"
    RUG = "rug"
    METAL = "metal"
    DARK_METAL = "dark_metal"
    SCREEN = "screen"
    CERAMIC = "ceramic"
    STONE = "stone"
    PLASTIC = "plastic"
    GLASS = "glass"
    LEAVES = "leaves"
    POT = "pot"
    SOIL = "soil"
    CARDBOARD = "cardboard"
    BOOKS = "books"
    PAINTING = "painting"
    LAMPSHADE = "lampshade"
    LIGHT = "light"
    OUTSIDE = "outside"


F = Family


class Slot(StrEnum):
    """The material slots the generator asks for (layout and furniture); :attr:`spec` says
    what each is made of. Per-room surfaces use :func:`floor_slot` and :func:`wall_slot`."""

    CEILING = "ceiling"
    EXTERIOR = "exterior"
    WOOD_LIGHT = "wood_light"
    WOOD_DARK = "wood_dark"
    DOOR_WOOD = "door_wood"
    PAINT = "paint"
    WHITE_PAINT = "white_paint"
    FABRIC_A = "fabric_a"
    FABRIC_B = "fabric_b"
    FABRIC_C = "fabric_c"
    BEDDING = "bedding"
    RUG_A = "rug_a"
    RUG_B = "rug_b"
    METAL = "metal"
    DARK_METAL = "dark_metal"
    SCREEN = "screen"
    CERAMIC = "ceramic"
    STONE = "stone"
    PLASTIC_WHITE = "plastic_white"
    GLASS = "glass"
    LEAVES = "leaves"
    POT = "pot"
    SOIL = "soil"
    CARDBOARD = "cardboard"
    BOOKS = "books"
    PAINTING_0 = "painting_0"
    PAINTING_1 = "painting_1"
    PAINTING_2 = "painting_2"
    LAMPSHADE = "lampshade"
    LIGHT = "light"
    OUTSIDE = "outside"

    @property
    def spec(self) -> SlotSpec:
        return SLOT_SPECS[self]


@dataclass(frozen=True)
class SlotSpec:
    """What a slot is made of.

    Attributes:
        family: texture recipe and physical finish.
        small: a small part (handles, screens, pots): a quarter of the texture resolution.
        dark: wood in the scene's dark tone (else its light one).
        white: plain white paint (else a colour of the scene's scheme).
        accent: fabric hue offset in units of the scheme's accent (None: a random hue).
    """

    family: Family
    small: bool = False
    dark: bool = False
    white: bool = False
    accent: int | None = None


SLOT_SPECS: dict[Slot, SlotSpec] = {
    Slot.CEILING: SlotSpec(F.CEILING), Slot.EXTERIOR: SlotSpec(F.EXTERIOR),
    Slot.WOOD_LIGHT: SlotSpec(F.WOOD), Slot.WOOD_DARK: SlotSpec(F.WOOD, dark=True), Slot.DOOR_WOOD: SlotSpec(F.WOOD),
    Slot.PAINT: SlotSpec(F.PAINT), Slot.WHITE_PAINT: SlotSpec(F.PAINT, white=True),
    Slot.FABRIC_A: SlotSpec(F.FABRIC, accent=0), Slot.FABRIC_B: SlotSpec(F.FABRIC, accent=1),
    Slot.FABRIC_C: SlotSpec(F.FABRIC, accent=-1), Slot.BEDDING: SlotSpec(F.BEDDING),
    Slot.RUG_A: SlotSpec(F.RUG), Slot.RUG_B: SlotSpec(F.RUG),
    Slot.METAL: SlotSpec(F.METAL, small=True), Slot.DARK_METAL: SlotSpec(F.DARK_METAL, small=True),
    Slot.SCREEN: SlotSpec(F.SCREEN, small=True), Slot.CERAMIC: SlotSpec(F.CERAMIC, small=True),
    Slot.STONE: SlotSpec(F.STONE), Slot.PLASTIC_WHITE: SlotSpec(F.PLASTIC, small=True),
    Slot.GLASS: SlotSpec(F.GLASS, small=True), Slot.LEAVES: SlotSpec(F.LEAVES), Slot.POT: SlotSpec(F.POT, small=True),
    Slot.SOIL: SlotSpec(F.SOIL, small=True), Slot.CARDBOARD: SlotSpec(F.CARDBOARD), Slot.BOOKS: SlotSpec(F.BOOKS),
    Slot.PAINTING_0: SlotSpec(F.PAINTING), Slot.PAINTING_1: SlotSpec(F.PAINTING), Slot.PAINTING_2: SlotSpec(F.PAINTING),
    Slot.LAMPSHADE: SlotSpec(F.LAMPSHADE, small=True), Slot.LIGHT: SlotSpec(F.LIGHT), Slot.OUTSIDE: SlotSpec(F.OUTSIDE),
}
# Families whose textures are small whatever the slot's name.
SMALL_FAMILIES = frozenset({F.METAL, F.DARK_METAL, F.SCREEN, F.GLASS})


def floor_slot(room: int) -> str:
    """The floor slot of room ``room`` (one material per room)."""
    return f"floor_{room}"


def wall_slot(room: int) -> str:
    """The wall slot of the wall faces towards room ``room``."""
    return f"wall_{room}"


# Slot-name prefixes of numbered slots ("wall_3", "floor_0", "rug_b", "painting_2").
PREFIXES: tuple[tuple[str, Family], ...] = (("wall_", F.WALL), ("floor_", F.FLOOR), ("fabric", F.FABRIC),
                                            ("rug", F.RUG), ("painting", F.PAINTING))
# Words in an unknown slot name, in priority order ("lamp_metal_shade" is metal).
KEYWORDS: tuple[tuple[frozenset[str], Family], ...] = tuple((frozenset(w.split()), f) for w, f in (
    ("glass mirror pane", F.GLASS),
    ("screen display", F.SCREEN),
    ("metal metallic chrome steel brass copper iron aluminium aluminum handle handles knob knobs hinge tap faucet "
     "fitting fittings rail", F.METAL),
    ("lampshade shade", F.LAMPSHADE),
    ("bedding sheet sheets duvet blanket mattress pillow pillows", F.BEDDING),
    ("fabric cushion cushions upholstery cloth curtain curtains textile towel seat", F.FABRIC),
    ("rug carpet mat", F.RUG),
    ("ceramic porcelain tile tiles glaze", F.CERAMIC),
    ("stone marble granite concrete worktop", F.STONE),
    ("wood wooden oak walnut birch pine plank timber veneer", F.WOOD),
    ("paint painted lacquer lacquered enamel", F.PAINT),
    ("plastic rubber vinyl", F.PLASTIC),
    ("leaf leaves plant foliage", F.LEAVES),
    ("book books paper", F.BOOKS),
    ("picture poster canvas art", F.PAINTING),
    ("pot vase", F.POT),
    ("soil earth", F.SOIL),
    ("cardboard box", F.CARDBOARD),
))
# Fallback by the object's class name (panosuncg.scenes.classes) when the slot name says nothing.
CLASS_FAMILY: dict[str, Family] = {
    "wall": F.WALL, "floor": F.FLOOR, "ceiling": F.CEILING, "door": F.WOOD, "window": F.PAINT, "light": F.PAINT,
    "bed": F.BEDDING, "chair": F.WOOD, "table": F.WOOD, "desk": F.WOOD, "sofa": F.FABRIC, "bookshelf": F.WOOD,
    "book": F.BOOKS, "cabinet": F.PAINT, "wardrobe": F.WOOD, "counter": F.STONE, "lamp": F.METAL, "tv": F.SCREEN,
    "monitor": F.SCREEN, "picture": F.PAINTING, "rug": F.RUG, "plant": F.LEAVES, "box": F.CARDBOARD,
    "nightstand": F.WOOD, "toilet": F.CERAMIC, "sink": F.CERAMIC, "bathtub": F.CERAMIC, "refrigerator": F.PLASTIC,
    "clutter": F.PLASTIC,
}


def slot_family(slot: str, cls: str | None = None) -> Family:
    """The :class:`Family` of material slot ``slot`` (never fails).

    A :class:`Slot`, then numbered prefix, then the first keyword among the slot's words
    (split at ``_``, ``-``, ``.``, spaces), then ``cls`` (the object's class name), then plastic.
    """
    if slot in SLOT_SPECS:
        return SLOT_SPECS[Slot(slot)].family
    for prefix, fam in PREFIXES:
        if slot.startswith(prefix):
            return fam
    words = set(slot.lower().replace("-", "_").replace(".", "_").replace(" ", "_").split("_"))
    for keys, fam in KEYWORDS:
        if words & keys:
            return fam
    return CLASS_FAMILY.get(cls or "", F.PLASTIC)


def slot_spec(slot: str, cls: str | None = None) -> SlotSpec:
    """The :class:`SlotSpec` of any slot string: a :class:`Slot`'s own, else its
    :func:`slot_family` with tone words read from the name (``"oak_dark"``, ``"white_lacquer"``)."""
    if slot in SLOT_SPECS:
        return SLOT_SPECS[Slot(slot)]
    family, words = slot_family(slot, cls), set(slot.split("_"))
    return SlotSpec(family, small=family in SMALL_FAMILIES, dark="dark" in words, white="white" in words)


def _u(lo: float, hi: float):
    return lambda rng: float(rng.uniform(lo, hi))


# Physical finish per family: (BSDF kind or None to keep the recipe's, GGX alpha draw, coat ior draw).
# Coats are dielectric (ior ~1.5: varnish, paint binder, glaze, glass); fabrics, paper and plaster stay Lambertian.
FINISH: dict[Family, tuple[str | None, object, object]] = {
    F.WALL: (None, _u(0.05, 0.2), _u(1.45, 1.55)),     # plaster diffuse; glazed bathroom tiles
    F.FLOOR: (None, _u(0.08, 0.4), _u(1.45, 1.55)),    # varnished planks, glazed tiles; carpet diffuse
    F.WOOD: (None, _u(0.15, 0.45), _u(1.45, 1.55)),    # varnish (glossy_probability) or oiled (diffuse)
    F.PAINT: ("roughplastic", _u(0.12, 0.45), _u(1.45, 1.55)),
    F.DARK_METAL: ("roughplastic", _u(0.2, 0.5), _u(1.45, 1.55)),  # powder-coated steel
    F.SCREEN: ("roughplastic", _u(0.02, 0.05), _u(1.5, 1.52)),
    F.CERAMIC: ("roughplastic", _u(0.02, 0.08), _u(1.5, 1.55)),
    F.STONE: ("roughplastic", _u(0.03, 0.25), _u(1.5, 1.6)),
    F.PLASTIC: ("roughplastic", _u(0.08, 0.35), _u(1.46, 1.55)),
    F.POT: ("roughplastic", _u(0.05, 0.35), _u(1.5, 1.55)),
    F.GLASS: ("roughplastic", _u(0.02, 0.03), _u(1.5, 1.52)),
}
# Metals of fittings, handles and lamp bodies (Mitsuba's tabulated conductors) and their GGX alpha:
# brushed aluminium, chrome, brass-like gold, copper.
METALS = (("Al", 0.12, 0.35), ("Al", 0.12, 0.35), ("Cr", 0.02, 0.08), ("Au", 0.08, 0.3), ("Cu", 0.08, 0.3))


class MaterialLibrary:
    """The materials of one scene, created on demand by slot name, deterministically.

    A slot (e.g. ``"wood_light"``, ``"fabric_a"``, ``"floor_2"``) always maps to the
    same material within a scene; its texture draws from its own child generator, so
    the order in which slots are requested does not change the textures.
    """

    def __init__(self, seed: int, px: int, glossy_probability: float):
        self.px = px
        self.glossy_p = glossy_probability
        self.seed = seed
        rng = np.random.Generator(np.random.PCG64([seed, 1]))
        self.hue = rng.uniform(0, 1)
        self.scheme = rng.choice([0.08, 0.5, 0.33, 0.12])  # accent hue offset
        wood = rng.choice(len(WOODS), 2, replace=False)
        self.wood_light, self.wood_dark = sorted((WOODS[i] for i in wood), key=sum, reverse=True)
        self.materials: list[Material] = []
        self.index: dict[str, int] = {}

    def _rng(self, slot: str) -> np.random.Generator:
        return np.random.Generator(np.random.PCG64([self.seed, 2, *slot.encode()]))

    def get(self, slot: str, room_type: str | None = None, cls: str | None = None) -> int:
        """Index of the material for ``slot`` (created the first time; any string works).

        ``cls`` (the object's class name) picks the family of a slot whose name says
        nothing (:func:`slot_family`); it is only read when the slot is first created.
        """
        if slot not in self.index:
            self.index[slot] = len(self.materials)
            self.materials.append(self._make(str(slot), room_type, slot_spec(slot, cls)))
        return self.index[slot]

    def _make(self, slot: str, room_type: str | None, spec: SlotSpec) -> Material:
        n = max(32, self.px // 4) if spec.small else self.px
        m = RECIPES[spec.family](self, slot, spec, room_type, self._rng(slot), n)
        m.family = str(spec.family)
        self._finish(m, spec.family, np.random.Generator(np.random.PCG64([self.seed, 5, *slot.encode()])))
        return m

    @staticmethod
    def _finish(m: Material, family: Family, rng: np.random.Generator) -> None:
        """Seeded physical finish of ``family`` (its own generator: the textures do not change)."""
        if family == Family.METAL:
            name, lo, hi = METALS[int(rng.integers(len(METALS)))]
            m.kind, m.conductor, m.roughness = "roughconductor", name, float(rng.uniform(lo, hi))
            return
        if family == Family.PAINTING and rng.random() < 0.5:  # a print behind picture glass
            m.kind, m.roughness, m.ior = "roughplastic", float(rng.uniform(0.02, 0.03)), 1.5
            return
        if family == Family.BOOKS and rng.random() < 0.3:  # glossy covers
            m.kind, m.roughness, m.ior = "roughplastic", float(rng.uniform(0.25, 0.5)), 1.5
            return
        if family not in FINISH:
            return
        kind, alpha, ior = FINISH[family]
        if kind is not None:
            m.kind = kind
        if m.kind == "roughplastic":
            m.roughness, m.ior = alpha(rng), ior(rng)


# ----------------------------------------------------------------------------- recipes
# One texture recipe per family: (library, slot, spec, room type, the slot's generator, texture px) -> Material.

Recipe = Callable[[MaterialLibrary, str, SlotSpec, "str | None", np.random.Generator, int], Material]


def _wall(lib, slot, spec, room_type, rng, n) -> Material:
    h = lib.hue
    if room_type == "bathroom" and rng.random() < 0.7:
        c = hsv(h + rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.2), rng.uniform(0.8, 0.95))
        return Material(slot, "roughplastic", c, tiles(rng, n, c, (0.6, 0.6, 0.6)), 0.15, rng.uniform(0.6, 1.2))
    if rng.random() < 0.45:  # white-ish walls
        c = hsv(h + rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.06), rng.uniform(0.78, 0.9))
    else:
        c = hsv(h + rng.uniform(-0.18, 0.18), rng.uniform(0.06, 0.25), rng.uniform(0.62, 0.86))
    if rng.random() < 0.22:
        a = hsv(h + lib.scheme, rng.uniform(0.1, 0.35), rng.uniform(0.45, 0.8))
        return Material(slot, "diffuse", c, wallpaper(rng, n, c, a), 0.5, rng.uniform(0.4, 0.9))
    return Material(slot, "diffuse", c, plaster(rng, n, c), 0.5, 1.5)


def _floor(lib, slot, spec, room_type, rng, n) -> Material:
    kinds = FLOOR_BY_ROOM.get(room_type or "living_room", FLOOR_BY_ROOM["living_room"])
    kind = kinds[int(rng.integers(len(kinds)))]
    if kind == "planks":
        w = _jitter(rng, lib.wood_light if rng.random() < 0.6 else lib.wood_dark, 0.1)
        gl = rng.random() < lib.glossy_p
        return Material(slot, "roughplastic" if gl else "diffuse", tuple(w), planks(rng, n, w), 0.25, rng.uniform(1.5, 2.5))
    if kind == "carpet":
        c = hsv(lib.hue + rng.uniform(-0.2, 0.2), rng.uniform(0.05, 0.35), rng.uniform(0.35, 0.75))
        return Material(slot, "diffuse", c, carpet(rng, n, c), 0.5, 0.5)
    c = hsv(rng.uniform(0, 1), rng.uniform(0.0, 0.25), rng.uniform(0.45, 0.9))
    chk = hsv(lib.hue, 0.1, 0.3) if rng.random() < 0.15 else None
    return Material(slot, "roughplastic", c, tiles(rng, n, c, _jitter(rng, (0.55, 0.55, 0.52)), checker=chk), 0.2,
                    rng.uniform(0.6, 1.6))


def _plaster(saturation: float, value: float, texture_size_m: float) -> Recipe:
    """A plain plaster surface of the scene's hue (ceiling, facade)."""
    def recipe(lib, slot, spec, room_type, rng, n) -> Material:
        c = hsv(lib.hue, saturation, value)
        return Material(slot, "diffuse", c, plaster(rng, n, c), 0.5, texture_size_m)
    return recipe


def _wood(lib, slot, spec, room_type, rng, n) -> Material:
    w = _jitter(rng, lib.wood_dark if spec.dark else lib.wood_light, 0.05)
    gl = rng.random() < lib.glossy_p
    return Material(slot, "roughplastic" if gl else "diffuse", tuple(w), wood(rng, n, w), 0.3, 1.0)


def _paint(lib, slot, spec, room_type, rng, n) -> Material:
    if spec.white:
        c = hsv(lib.hue, 0.02, 0.92)
        return Material(slot, "roughplastic", c, plaster(rng, n, c), 0.35, 1.0)
    # painted cabinet fronts
    c = hsv(lib.hue + lib.scheme * rng.choice([0, 1]), rng.uniform(0.0, 0.3), rng.uniform(0.35, 0.95))
    return Material(slot, "roughplastic", c, plaster(rng, n, c), 0.3, 1.0)


def _fabric(lib, slot, spec, room_type, rng, n) -> Material:
    hue = rng.uniform(0, 1)  # drawn for every fabric, so the named ones keep their stream
    # A plain 0.0 for the scheme's own hue: the colour's repr (float vs numpy float) enters the content hash.
    off = hue if spec.accent is None else spec.accent * lib.scheme if spec.accent else 0.0
    c = hsv(lib.hue + off + rng.uniform(-0.04, 0.04), rng.uniform(0.15, 0.55), rng.uniform(0.3, 0.8))
    return Material(slot, "diffuse", c, fabric(rng, n, c), 0.5, 0.3)


def _bedding(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(lib.hue + rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.12), rng.uniform(0.82, 0.95))
    return Material(slot, "diffuse", c, fabric(rng, n, c), 0.5, 0.3)


def _rug(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(lib.hue + rng.uniform(-0.3, 0.3), rng.uniform(0.2, 0.6), rng.uniform(0.3, 0.75))
    a = hsv(lib.hue + lib.scheme, rng.uniform(0.2, 0.5), rng.uniform(0.6, 0.9))
    return Material(slot, "diffuse", c, patterned_rug(rng, n, c, a), 0.5, rng.uniform(0.8, 1.6))


def _metal(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(0, 0, rng.uniform(0.55, 0.85))
    return Material(slot, "roughconductor", c, metal(rng, n, c), rng.uniform(0.15, 0.35), 0.5)


def _dark_metal(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(0, 0, rng.uniform(0.12, 0.25))
    return Material(slot, "roughplastic", c, metal(rng, n, c), 0.3, 0.5)


def _screen(lib, slot, spec, room_type, rng, n) -> Material:
    c = (0.03, 0.03, 0.035)
    return Material(slot, "roughplastic", c, metal(rng, n, c), 0.05, 0.5)


def _ceramic(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(lib.hue, 0.02, 0.94)
    return Material(slot, "roughplastic", c, plaster(rng, n, c), 0.08, 1.0)


def _stone(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(rng.uniform(0, 1), rng.uniform(0, 0.1), rng.uniform(0.3, 0.92))
    v = np.asarray(c) * rng.uniform(0.4, 0.7)
    return Material(slot, "roughplastic", c, stone(rng, n, c, v), 0.12, 0.8)


def _plastic(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(lib.hue, 0.02, rng.uniform(0.85, 0.95))
    return Material(slot, "roughplastic", c, plaster(rng, n, c), 0.2, 1.0)


def _leaves(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(rng.uniform(0.22, 0.36), rng.uniform(0.45, 0.75), rng.uniform(0.35, 0.6))
    return Material(slot, "diffuse", c, leaves(rng, n, c), 0.5, 0.25)


def _pot(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(rng.choice([0.05, 0.07, lib.hue]), rng.uniform(0.1, 0.6), rng.uniform(0.35, 0.85))
    return Material(slot, "roughplastic", c, plaster(rng, n, c), 0.3, 0.5)


def _soil(lib, slot, spec, room_type, rng, n) -> Material:
    c = (0.2, 0.14, 0.09)
    return Material(slot, "diffuse", c, carpet(rng, n, c), 0.5, 0.3)


def _cardboard(lib, slot, spec, room_type, rng, n) -> Material:
    c = _jitter(rng, (0.66, 0.5, 0.33), 0.08)
    return Material(slot, "diffuse", tuple(c), cardboard(rng, n, c), 0.5, 0.6)


def _books(lib, slot, spec, room_type, rng, n) -> Material:
    cols = np.array([hsv(rng.uniform(0, 1), rng.uniform(0.3, 0.8), rng.uniform(0.25, 0.8)) for _ in range(8)])
    return Material(slot, "diffuse", tuple(cols.mean(0)), book_spines(rng, n, cols), 0.5, 0.5)


def _painting(lib, slot, spec, room_type, rng, n) -> Material:
    cols = np.array([hsv(lib.hue + rng.uniform(-0.5, 0.5), rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.95))
                     for _ in range(4)])
    return Material(slot, "diffuse", tuple(cols.mean(0)), painting(rng, n, cols), 0.5, 1.0)


def _lampshade(lib, slot, spec, room_type, rng, n) -> Material:
    c = hsv(lib.hue + rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.3), rng.uniform(0.8, 0.95))
    return Material(slot, "diffuse", c, fabric(rng, n, c), 0.5, 0.3)


def _light(lib, slot, spec, room_type, rng, n) -> Material:
    return Material(slot, "diffuse", (0.9, 0.9, 0.9), None, 0.5, 1.0)


def _outside(lib, slot, spec, room_type, rng, n) -> Material:
    tex = outside_view(rng, n)
    return Material(slot, "diffuse", tuple(tex.reshape(-1, 3).mean(0) / 255), tex, 0.5, 4.0)


def _glass(lib, slot, spec, room_type, rng, n) -> Material:
    """Opaque glassware: a dark tinted body under a smooth coat."""
    c = hsv(rng.choice([0.33, 0.5, 0.58, lib.hue]), rng.uniform(0.05, 0.3), rng.uniform(0.05, 0.2))
    return Material(slot, "roughplastic", c, plaster(rng, n, c), 0.02, 0.5)


RECIPES: dict[Family, Recipe] = {
    F.WALL: _wall, F.FLOOR: _floor, F.CEILING: _plaster(0.02, 0.93, 2.0), F.EXTERIOR: _plaster(0.05, 0.7, 2.0), F.WOOD: _wood,
    F.PAINT: _paint, F.FABRIC: _fabric, F.BEDDING: _bedding, F.RUG: _rug, F.METAL: _metal, F.DARK_METAL: _dark_metal,
    F.SCREEN: _screen, F.CERAMIC: _ceramic, F.STONE: _stone, F.PLASTIC: _plastic, F.GLASS: _glass, F.LEAVES: _leaves,
    F.POT: _pot, F.SOIL: _soil, F.CARDBOARD: _cardboard, F.BOOKS: _books, F.PAINTING: _painting,
    F.LAMPSHADE: _lampshade, F.LIGHT: _light, F.OUTSIDE: _outside,
}
