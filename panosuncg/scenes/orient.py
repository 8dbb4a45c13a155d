"""Up axis and units of a mesh file, detected from its geometry.

Up axis: for each file axis, the faces perpendicular to it are binned by position along
it; the two largest levels are the candidates for floor and ceiling. The axis whose two
largest levels hold the most area wins, weighted up where the horizontal surfaces between
them (seats, table tops) sit clearly nearer one of them, and for the file format's
convention (so a bare cube of a room keeps its format's up axis). The sign puts the horizontal surfaces
between those levels (seats, table tops: furniture stands on the floor) nearer the floor than the ceiling; where that is not
clear, the format's convention decides.

Units: the distance between those two levels is the storey height; it is read as metres
(1.5-12), centimetres (150-1200) or millimetres (1500-12000).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UP_CHOICES = ("auto", "x", "y", "z", "-x", "-y", "-z")
Y_UP_FORMATS = (".obj", ".glb", ".gltf", ".fbx", ".dae")
PRIOR_BONUS = 1.25
UNITS = ((1.0, "m", 1.5, 12.0), (0.01, "cm", 150.0, 1200.0), (0.001, "mm", 1500.0, 12000.0))

# file axis -> world, rows: world x, y, z as file coordinates (proper rotations)
_ROT = {
    "z": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    "-z": [[1, 0, 0], [0, -1, 0], [0, 0, -1]],
    "y": [[1, 0, 0], [0, 0, -1], [0, 1, 0]],  # glTF: file (x, y, z) = world (x, z, -y)
    "-y": [[1, 0, 0], [0, 0, 1], [0, -1, 0]],
    "x": [[0, 1, 0], [0, 0, 1], [1, 0, 0]],
    "-x": [[0, -1, 0], [0, 0, 1], [-1, 0, 0]],
}


def rotation(up: str) -> np.ndarray:
    """[3, 3] proper rotation taking the file's ``up`` direction to world +z."""
    return np.asarray(_ROT[up], dtype=np.float64)


@dataclass
class AxisReport:
    """What the geometry says about the up axis (file frame, file units)."""

    up: str                    # the detected signed axis, e.g. "y"
    scores: dict[str, float]   # per unsigned axis: share of area in its two largest levels
    storey: dict[str, float]   # per unsigned axis: distance between those levels
    content_at: dict[str, float]  # per axis: where the other geometry sits, 0 = low level, 1 = high
    ambiguous: bool

    def describe(self) -> str:
        s = ", ".join(f"{a} {self.scores[a]:.2f}" for a in "xyz")
        return f"share of area in the two largest levels per axis: {s}"


def face_stats(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centroids [M, 3], unit normals [M, 3], areas [M]) of triangles."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    a = np.linalg.norm(n, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(a[:, None] > 0, n / np.maximum(a, 1e-300)[:, None], 0.0)
    return tri.mean(1), unit, a / 2


def _levels(coord: np.ndarray, area: np.ndarray, extent: float) -> tuple[float, float, float, float]:
    """(low level, high level, area of both, bin) of the two largest levels of faces along one axis."""
    b = max(extent / 400.0, 1e-9)
    bins = np.floor(coord / b).astype(np.int64)
    lv, inv = np.unique(bins, return_inverse=True)
    acc = np.bincount(inv, weights=area)
    # merge neighbouring bins so a level split by the binning is not counted twice
    acc3 = acc.copy()
    acc3[1:] += np.where(np.diff(lv) == 1, acc[:-1], 0)
    acc3[:-1] += np.where(np.diff(lv) == 1, acc[1:], 0)
    order = np.argsort(-acc3, kind="stable")
    first = order[0]
    far = order[np.abs(lv[order] - lv[first]) * b > 0.1 * extent]
    if len(far) == 0:
        return float(lv[first] * b), float(lv[first] * b), float(acc3[first]), b
    second = far[0]
    lo, hi = sorted((float((lv[first] + 0.5) * b), float((lv[second] + 0.5) * b)))
    return lo, hi, float(acc3[first] + acc3[second]), b


def detect_up(cent: np.ndarray, normal: np.ndarray, area: np.ndarray, prior: str) -> AxisReport:
    """The up axis suggested by the geometry (see the module docstring); ``prior`` is "y" or "z"."""
    total = float(area.sum()) or 1.0
    extent = np.ptp(cent, axis=0) if len(cent) else np.ones(3)
    scores, storey, content, levels = {}, {}, {}, {}
    for k, ax in enumerate("xyz"):
        perp = np.abs(normal[:, k]) > 0.95
        if not perp.any() or extent[k] <= 0:
            scores[ax], storey[ax], content[ax] = 0.0, 0.0, 0.5
            continue
        lo, hi, both, b = _levels(cent[perp, k], area[perp], float(extent[k]))
        scores[ax] = both / total
        storey[ax] = hi - lo
        t = (cent[:, k] - lo) / (hi - lo) if hi > lo else np.full(len(cent), 0.5)
        inner = perp & (t > 0.02) & (t < 0.98)  # seats, tops, shelves between floor and ceiling
        content[ax] = float(np.average(t[inner], weights=area[inner])) if area[inner].sum() > 0 else 0.5
        levels[ax] = (lo, hi)
    weighted = {a: s * (PRIOR_BONUS if a == prior else 1.0) * (1 + 2 * abs(content[a] - 0.5)) for a, s in scores.items()}
    best = max("xyz", key=lambda a: (weighted[a], a == prior))
    runner = max((a for a in "xyz" if a != best), key=lambda a: weighted[a])
    ambiguous = weighted[runner] > 0.9 * weighted[best]
    sign = "-" if content[best] > 0.55 else ""
    return AxisReport(sign + best, scores, storey, content, ambiguous)


def detect_unit(storey: float) -> tuple[float, str] | None:
    """(metres per file unit, unit name) for a storey height in file units, or None if implausible."""
    for scale, name, lo, hi in UNITS:
        if lo <= storey <= hi:
            return scale, name
    return None
