"""Object dimensions as data: the ranges the item builders draw their sizes from (metres).

A :class:`Size` is drawn width, depth, height in that order (one uniform draw each), so a
table entry and a builder's three draws are the same random stream. The other records list
their fields in the order the builder draws them; a :class:`Fixed` field draws nothing.
Ratios marked so are dimensionless. Shape details below an item's overall size (leaf
jitter, book gaps, hook spacing) stay in the builders.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BED", "BOOK", "BOWL", "CABINETS", "CHAIR_BACK", "FLOOR_LAMP", "PENDANT", "PICTURE", "PLANTS", "RUG", "SCREENS",
    "SIZES", "SOFAS", "TABLES", "TABLE_LAMP", "VASE", "BedSize", "Fixed", "LampSize", "PictureSize", "PlantSize",
    "Range", "RugSize", "ScreenSize", "Size", "SofaSize", "VaseSize",
]


@dataclass(frozen=True)
class Range:
    """A uniform range [lo, hi) in metres."""

    lo: float
    hi: float

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.lo, self.hi))


@dataclass(frozen=True)
class Fixed:
    """A size that is not drawn (consumes nothing from the random stream)."""

    value: float

    def draw(self, rng: np.random.Generator) -> float:
        return self.value


@dataclass(frozen=True)
class Size:
    """Width (local x), depth (local y) and height (local z) ranges of an item."""

    width: Range
    depth: Range
    height: Range

    @classmethod
    def of(cls, width: tuple[float, float], depth: tuple[float, float], height: tuple[float, float]) -> Size:
        return cls(Range(*width), Range(*depth), Range(*height))

    def draw(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """(width, depth, height), drawn in that order."""
        return self.width.draw(rng), self.depth.draw(rng), self.height.draw(rng)


@dataclass(frozen=True)
class BedSize:
    """A bed: a standard mattress width plus a little, its length, frame, mattress and headboard heights."""

    widths: tuple[float, ...]
    width_extra: Range
    length: Range
    frame: Range
    mattress: Range
    headboard: Range  # above the mattress top
    cover: Range  # fraction of the length the blanket covers


BED = BedSize(widths=(0.9, 1.2, 1.4, 1.6, 1.8), width_extra=Range(-0.02, 0.05), length=Range(1.95, 2.15),
              frame=Range(0.22, 0.34), mattress=Range(0.16, 0.26), headboard=Range(0.35, 0.75),
              cover=Range(0.55, 0.75))
CHAIR_BACK = Range(0.35, 0.5)  # backrest height above the seat

# Items by builder; chairs' heights are their seat heights.
SIZES: dict[str, Size] = {
    "nightstand": Size.of((0.4, 0.55), (0.35, 0.45), (0.45, 0.6)),
    "wardrobe": Size.of((0.9, 2.0), (0.55, 0.62), (1.9, 2.2)),
    "bookshelf": Size.of((0.6, 1.2), (0.28, 0.36), (1.1, 2.0)),
    "desk": Size.of((1.0, 1.6), (0.6, 0.75), (0.72, 0.76)),
    "chair": Size.of((0.42, 0.5), (0.42, 0.5), (0.44, 0.48)),
    "office_chair": Size.of((0.46, 0.54), (0.46, 0.52), (0.45, 0.5)),
    "refrigerator": Size.of((0.6, 0.75), (0.62, 0.7), (1.75, 2.0)),
    "bathtub": Size.of((1.5, 1.8), (0.7, 0.8), (0.5, 0.58)),
}
TABLES: dict[str, Size] = {
    "coffee": Size.of((0.8, 1.25), (0.5, 0.7), (0.38, 0.46)),
    "dining": Size.of((1.1, 1.8), (0.75, 1.0), (0.73, 0.77)),
    "side": Size.of((0.4, 0.55), (0.4, 0.55), (0.45, 0.6)),
}
CABINETS: dict[str, Size] = {
    "sideboard": Size.of((1.0, 1.8), (0.4, 0.5), (0.7, 0.9)),
    "tv": Size.of((1.0, 1.7), (0.38, 0.48), (0.4, 0.55)),
    "dresser": Size.of((0.8, 1.3), (0.42, 0.52), (0.7, 0.9)),
    "shoe": Size.of((0.6, 1.1), (0.3, 0.38), (0.8, 1.1)),
    "filing": Size.of((0.4, 0.9), (0.45, 0.55), (0.6, 1.2)),
    "tall": Size.of((0.35, 0.5), (0.3, 0.38), (1.4, 1.8)),
    "vanity": Size.of((0.6, 1.0), (0.44, 0.5), (0.8, 0.86)),
    "upper": Size.of((0.6, 0.6), (0.33, 0.36), (0.65, 0.75)),
}


@dataclass(frozen=True)
class SofaSize:
    """A sofa: per-seat width, arms, depth and the heights of seat, back and arms."""

    arm: Range | Fixed  # width of each arm
    seat_width: Range
    depth: Range
    seat_height: Range
    back_height: Range
    arm_height: Range
    back_thickness: Range
    leg_height: Range


# "compact": slim arms, narrow seats, a low back (small living rooms and studios).
SOFAS: dict[str, SofaSize] = {
    "regular": SofaSize(Range(0.1, 0.2), Range(0.55, 0.7), Range(0.82, 0.95), Range(0.4, 0.46), Range(0.72, 0.9),
                        Range(0.52, 0.6), Range(0.16, 0.24), Range(0.04, 0.12)),
    "compact": SofaSize(Fixed(0.1), Range(0.5, 0.55), Range(0.8, 0.86), Range(0.4, 0.46), Range(0.66, 0.72),
                        Range(0.52, 0.6), Range(0.16, 0.24), Range(0.04, 0.12)),
}


@dataclass(frozen=True)
class ScreenSize:
    """A monitor or TV: panel width, height as a ratio of it, thickness and the stand's lift."""

    width: Range
    aspect: Range  # height / width
    thickness: float
    lift: Range  # panel bottom above the foot, when on a stand


SCREENS: dict[str, ScreenSize] = {
    "monitor": ScreenSize(Range(0.45, 0.65), Range(0.54, 0.6), 0.025, Range(0.1, 0.18)),
    "tv": ScreenSize(Range(0.9, 1.45), Range(0.54, 0.6), 0.05, Range(0.05, 0.08)),
}


@dataclass(frozen=True)
class PictureSize:
    """A framed picture: outer width and height, frame width and depth."""

    width: Range
    height: Range
    frame: Range
    frame_depth: float


PICTURE = PictureSize(Range(0.3, 1.0), Range(0.3, 0.8), Range(0.02, 0.05), 0.03)


@dataclass(frozen=True)
class RugSize:
    """A free-standing rug (room programs pass their own size for rugs under beds and tables)."""

    width: Range
    depth: Range


RUG = RugSize(Range(1.2, 2.4), Range(0.8, 1.8))


@dataclass(frozen=True)
class PlantSize:
    """A potted plant: pot radius, pot height and foliage spread as ratios of it, foliage height."""

    pot_radius: Range
    pot_height: Range  # ratio of the pot radius
    foliage_height: Range
    spread: Range  # ratio of the pot radius


PLANTS: dict[str, PlantSize] = {
    "floor": PlantSize(Range(0.11, 0.22), Range(1.2, 2.2), Range(0.3, 1.2), Range(1.2, 2.0)),
    "small": PlantSize(Range(0.05, 0.09), Range(1.2, 2.2), Range(0.12, 0.35), Range(1.2, 2.0)),
}


@dataclass(frozen=True)
class LampSize:
    """A lamp with a conical shade: shade radius, pole height (the shade's bottom), base radius,
    shade height and the shade's top radius as a ratio of its bottom radius."""

    shade_radius: Range
    pole: Range
    base_radius: Range
    shade_height: Range
    taper: Range  # ratio


TABLE_LAMP = LampSize(Range(0.1, 0.17), Range(0.22, 0.38), Range(0.06, 0.09), Range(0.16, 0.24), Range(0.6, 0.9))
FLOOR_LAMP = LampSize(Range(0.16, 0.25), Range(1.3, 1.6), Range(0.13, 0.18), Range(0.22, 0.32), Range(0.6, 0.85))
# A pendant hangs from the ceiling to where the room program says: no pole, a canopy of fixed size.
PENDANT = LampSize(Range(0.14, 0.24), Fixed(0.0), Fixed(0.06), Range(0.16, 0.28), Range(0.15, 0.4))


@dataclass(frozen=True)
class VaseSize:
    """A tapered cylinder on a table top: radius, height and the other end's radius as a ratio
    (a vase: its top; a bowl, whose radius is its rim: its foot)."""

    radius: Range
    height: Range
    taper: Range


VASE = VaseSize(Range(0.04, 0.08), Range(0.15, 0.35), Range(0.5, 1.2))
BOWL = VaseSize(Range(0.1, 0.16), Range(0.05, 0.09), Fixed(0.6))
BOOK = Size.of((0.15, 0.3), (0.12, 0.22), (0.02, 0.05))
