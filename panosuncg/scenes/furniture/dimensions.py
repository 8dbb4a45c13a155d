"""Object dimensions as data: the ranges the item builders draw their sizes from (metres).

A :class:`Size` is drawn width, depth, height in that order (one uniform draw each), so a
table entry and a builder's three draws are the same random stream.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BED", "CABINETS", "CHAIR_BACK", "SIZES", "TABLES", "BedSize", "Range", "Size"]


@dataclass(frozen=True)
class Range:
    """A uniform range [lo, hi) in metres."""

    lo: float
    hi: float

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.lo, self.hi))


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
