"""Free space at camera height, rasterised from the triangle mesh alone.

Only the geometry is used (no generator metadata), so imported meshes work too:

* obstacles: every triangle part between ``obstacle_low`` and ``obstacle_high`` above
  the floor (clipped to that slab, projected to the floor plane, rasterised
  conservatively: interiors by cell-centre inclusion, edges by dense sampling, so thin
  vertical walls are never lost);
* walkable floor: a downward ray from the slab's top at each cell centre must first
  hit an upward-facing face near z = 0 (so the outside of a building, a hole, or the
  inside of a piece of furniture is not walkable);
* clearance: the Euclidean distance transform of the free cells, in metres.

Since the slab spans every height within ``clearance`` of any camera, a camera at a
point whose planar clearance is ``c`` is at least ``c`` from the mesh in 3D (up to the
grid's rasterisation error, which ``grid_margin`` absorbs and the exact mesh check in
:mod:`panosuncg.trajectories.validate` verifies).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import trimesh
from scipy import ndimage

from panosuncg.errors import PanosuncgError

# Largest candidate block evaluated at once when rasterising triangle interiors.
_RASTER_CHUNK = 2_000_000


@dataclass(frozen=True)
class FreeSpace:
    """A floor-plan grid. Arrays are indexed ``[row, col]`` = ``[iy, ix]``.

    Attributes:
        origin: (2,) world xy of the centre of cell (0, 0), metres.
        cell: cell size, metres.
        obstacle: bool [H, W], geometry inside the obstacle slab.
        walkable: bool [H, W], floor found below the slab.
        dist: float64 [H, W], distance from each cell centre to the nearest blocked
            (obstacle or non-walkable) cell centre, metres; 0 on blocked cells.
        low, high: the obstacle slab, metres above the floor.
    """

    origin: np.ndarray
    cell: float
    obstacle: np.ndarray
    walkable: np.ndarray
    dist: np.ndarray
    low: float
    high: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.dist.shape

    def to_grid(self, xy: np.ndarray) -> np.ndarray:
        """World xy [..., 2] -> fractional (row, col) [..., 2]."""
        rc = (np.asarray(xy, dtype=np.float64)[..., :2] - self.origin) / self.cell
        return rc[..., ::-1]

    def to_world(self, rc: np.ndarray) -> np.ndarray:
        """(row, col) [..., 2] (fractional allowed) -> world xy [..., 2]."""
        return np.asarray(rc, dtype=np.float64)[..., ::-1] * self.cell + self.origin

    def distance_at(self, xy: np.ndarray) -> np.ndarray:
        """Bilinearly interpolated clearance (m) at world xy [N, 2]; 0 outside the grid."""
        rc = self.to_grid(xy).reshape(-1, 2)
        return ndimage.map_coordinates(self.dist, rc.T, order=1, mode="constant", cval=0.0)

    @cached_property
    def _gradient(self) -> tuple[np.ndarray, np.ndarray]:
        gy, gx = np.gradient(self.dist)
        return gx, gy

    def gradient_at(self, xy: np.ndarray) -> np.ndarray:
        """Unit direction [N, 2] (world xy) of increasing clearance at world xy [N, 2]; 0 where flat."""
        rc = self.to_grid(xy).reshape(-1, 2).T
        g = np.stack([ndimage.map_coordinates(c, rc, order=1, mode="nearest") for c in self._gradient], axis=1)
        n = np.linalg.norm(g, axis=1, keepdims=True)
        return np.where(n > 1e-9, g / np.maximum(n, 1e-9), 0.0)

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the grid's outer cell borders (for imshow)."""
        h, w = self.shape
        x0, y0 = self.origin - self.cell / 2
        return (x0, x0 + w * self.cell, y0, y0 + h * self.cell)


def compute_free_space(
    mesh: trimesh.Trimesh,
    cell: float = 0.05,
    low: float = 0.1,
    high: float = 2.0,
    floor_tolerance: float = 0.05,
) -> FreeSpace:
    """Rasterise the free space of ``mesh`` (world z-up, metres, floor at z = 0).

    Args:
        mesh: the scene's triangles.
        cell: grid cell size (m).
        low, high: the obstacle slab (m above the floor).
        floor_tolerance: floor hits are accepted at z in [-floor_tolerance, low].
    Raises:
        PanosuncgError: for an empty mesh or one without any walkable floor.
    """
    if len(mesh.faces) == 0:
        raise PanosuncgError("scene mesh has no triangles")
    lo_xy = mesh.bounds[0, :2] - 2 * cell
    hi_xy = mesh.bounds[1, :2] + 2 * cell
    w, h = (np.ceil((hi_xy - lo_xy) / cell).astype(int) + 1).tolist()
    if w * h > 40_000_000:
        raise PanosuncgError(f"free-space grid of {w} x {h} cells is too large; raise cell_size")
    origin = lo_xy

    obstacle = np.zeros((h, w), dtype=bool)
    tris = _slab_triangles(mesh, low, high)
    if len(tris):
        _rasterise(obstacle, (tris[:, :, :2] - origin) / cell)

    walkable = np.zeros((h, w), dtype=bool)
    rows, cols = np.nonzero(~obstacle)
    if len(rows):
        xy = np.stack([cols, rows], axis=1) * cell + origin
        walkable[rows, cols] = _floor_below(mesh, xy, high, low, floor_tolerance)
    if not walkable.any():
        raise PanosuncgError("scene mesh has no walkable floor (no horizontal faces near z = 0)")

    free = walkable & ~obstacle
    dist = ndimage.distance_transform_edt(free) * cell
    return FreeSpace(origin=origin, cell=float(cell), obstacle=obstacle, walkable=walkable,
                     dist=dist, low=float(low), high=float(high))


def _slab_triangles(mesh: trimesh.Trimesh, low: float, high: float) -> np.ndarray:
    """The parts of the mesh's triangles with low <= z <= high, as [T, 3, 3]."""
    tri = mesh.triangles
    z = tri[:, :, 2]
    touch = (z.max(axis=1) >= low) & (z.min(axis=1) <= high)
    inside = touch & (z.min(axis=1) >= low) & (z.max(axis=1) <= high)
    cut = touch & ~inside
    parts = [tri[inside]]
    if cut.any():
        v, f, _ = trimesh.intersections.slice_faces_plane(
            mesh.vertices, mesh.faces[cut], plane_normal=[0, 0, 1], plane_origin=[0, 0, low]
        )
        if len(f):
            v, f, _ = trimesh.intersections.slice_faces_plane(
                v, f, plane_normal=[0, 0, -1], plane_origin=[0, 0, high]
            )
            if len(f):
                parts.append(v[f])
    return np.concatenate(parts, axis=0)


def _rasterise(grid: np.ndarray, tri: np.ndarray) -> None:
    """Mark cells covered by 2D triangles [T, 3, 2] given in fractional (x, y) cell units.

    Interiors: cells whose centre lies inside the triangle. Edges: cells of points
    sampled every half cell along each edge, which also captures zero-area
    (vertical) triangles.
    """
    # Edges.
    a = tri.reshape(-1, 2)
    b = np.roll(tri, -1, axis=1).reshape(-1, 2)
    n = np.ceil(np.linalg.norm(b - a, axis=1) * 2).astype(np.int64) + 1
    idx = np.repeat(np.arange(len(a)), n)
    start = np.cumsum(n) - n
    t = (np.arange(n.sum()) - start[idx]) / np.maximum(n - 1, 1)[idx]
    pts = a[idx] + t[:, None] * (b - a)[idx]
    _mark(grid, np.rint(pts[:, 1]).astype(np.int64), np.rint(pts[:, 0]).astype(np.int64))

    # Interiors, in buckets of similar bounding-box size.
    p0, p1, p2 = tri[:, 0], tri[:, 1], tri[:, 2]
    area2 = (p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1]) - (p1[:, 1] - p0[:, 1]) * (p2[:, 0] - p0[:, 0])
    keep = np.abs(area2) > 1e-9
    tri, area2 = tri[keep], area2[keep]
    tri = np.where((area2 < 0)[:, None, None], tri[:, ::-1], tri)  # counter-clockwise
    bmin = np.floor(tri.min(axis=1)).astype(np.int64)
    size = (np.ceil(tri.max(axis=1)).astype(np.int64) - bmin + 1).max(axis=1)
    bucket = np.ceil(np.log2(np.maximum(size, 1))).astype(np.int64)
    for b_ in np.unique(bucket):
        k = 1 << int(b_)
        sel = np.nonzero(bucket == b_)[0]
        oy, ox = np.mgrid[0:k, 0:k]
        for chunk in np.array_split(sel, max(1, len(sel) * k * k // _RASTER_CHUNK + 1)):
            cx = bmin[chunk, 0, None] + ox.ravel()[None]  # [T, k*k]
            cy = bmin[chunk, 1, None] + oy.ravel()[None]
            t3 = tri[chunk]
            inside = np.ones(cx.shape, dtype=bool)
            for i in range(3):
                ex = t3[:, (i + 1) % 3] - t3[:, i]
                inside &= (ex[:, 0, None] * (cy - t3[:, i, 1, None])
                           - ex[:, 1, None] * (cx - t3[:, i, 0, None])) >= 0
            _mark(grid, cy[inside], cx[inside])


def _mark(grid: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> None:
    h, w = grid.shape
    ok = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    grid[rows[ok], cols[ok]] = True


def _floor_below(mesh: trimesh.Trimesh, xy: np.ndarray, top: float, low: float, tol: float) -> np.ndarray:
    """bool [N]: a downward ray from (x, y, top) first hits an upward face at z in [-tol, low].

    Starting at the slab's top means the inside of furniture lower than that is not
    floor (the ray hits its top). Facing up tells the floor from the bottom of a solid
    seen from inside; if no face at all faces up (a mesh with flipped winding), the
    orientation is ignored.
    """
    origins = np.column_stack([xy, np.full(len(xy), top)])
    dirs = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
    tri_idx = mesh.ray.intersects_first(origins, dirs)
    ok = tri_idx >= 0
    hit = np.zeros(len(xy), dtype=bool)
    if ok.any():
        faces = tri_idx[ok]
        nz = mesh.face_normals[faces, 2]
        horizontal = nz > 0.7 if (mesh.face_normals[:, 2] > 0.7).any() else np.abs(nz) > 0.7
        # The hit height: the face plane at (x, y); horizontal faces are near-flat.
        n = mesh.face_normals[faces]
        v0 = mesh.triangles[faces, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            z = v0[:, 2] - ((xy[ok] - v0[:, :2]) * n[:, :2]).sum(axis=1) / n[:, 2]
        hit[ok] = horizontal & (z >= -tol) & (z <= low)
    return hit
