"""The fixed semantic class table (written to dataset.json; ids never change meaning).

Id 0 is void: pixels with no geometry behind them and imported faces without a label.
New classes may only be appended.
"""

from __future__ import annotations

CLASSES: list[tuple[int, str]] = [
    (0, "unknown"),
    (1, "wall"),
    (2, "floor"),
    (3, "ceiling"),
    (4, "door"),
    (5, "window"),
    (6, "light"),
    (7, "outside"),
    (8, "bed"),
    (9, "chair"),
    (10, "table"),
    (11, "desk"),
    (12, "sofa"),
    (13, "bookshelf"),
    (14, "book"),
    (15, "cabinet"),
    (16, "wardrobe"),
    (17, "counter"),
    (18, "lamp"),
    (19, "tv"),
    (20, "monitor"),
    (21, "picture"),
    (22, "rug"),
    (23, "plant"),
    (24, "box"),
    (25, "nightstand"),
    (26, "toilet"),
    (27, "sink"),
    (28, "bathtub"),
    (29, "refrigerator"),
    (30, "clutter"),
]

CLASS_ID: dict[str, int] = {name: i for i, name in CLASSES}
CLASS_NAME: dict[int, str] = dict(CLASSES)

# Structural classes: everything else is furniture or an object.
STRUCTURE = frozenset(CLASS_ID[n] for n in ("wall", "floor", "ceiling", "door", "window", "light", "outside"))


def class_table() -> list[dict]:
    """The class table as ``[{"id": int, "name": str}, ...]`` for dataset.json."""
    return [{"id": i, "name": n} for i, n in CLASSES]
