"""Shape keys: the Mitsuba id of each part of a labelled object, and the labels read back from it.

A key is ``obj{instance:05d}_{semantic:03d}_{k}`` (``k`` numbers the parts of one instance);
the renderer maps a hit shape's ``id()`` back to ``(semantic, instance)`` through
:func:`shape_labels`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

__all__ = ["KEY", "parse_shape_key", "shape_key", "shape_labels"]

KEY = re.compile(r"^obj(\d{5})_(\d{3})_(\d+)$")


def shape_key(instance: int, semantic: int, k: int) -> str:
    """The key of part ``k`` of ``instance`` (class id ``semantic``)."""
    return f"obj{instance:05d}_{semantic:03d}_{k}"


def parse_shape_key(key: str) -> tuple[int, int] | None:
    """``(semantic, instance)`` of a :func:`shape_key`, None for any other id."""
    m = KEY.match(key)
    return (int(m.group(2)), int(m.group(1))) if m else None


def shape_labels(keys: Iterable[str]) -> dict[str, tuple[int, int]]:
    """Key -> ``(semantic, instance)`` for every shape key among ``keys`` (a scene dict works:
    its keys are iterated); other ids (sensor, emitters without labels) are skipped."""
    return {k: lab for k in keys if (lab := parse_shape_key(k)) is not None}
