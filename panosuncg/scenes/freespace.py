"""The free-space model: a floor-plan grid of obstacles, walkable floor and clearance.

One model serves every stage that asks where a body fits: the scene validator
(:mod:`panosuncg.scenes.validate`: every room reachable), furniture routing
(:mod:`panosuncg.scenes.furniture.placement`: door corridors) and the trajectory
planner (:mod:`panosuncg.trajectories.planner`). A :class:`FreeSpace` is built

* from a triangle mesh (:func:`compute_free_space`, geometry only, so imported meshes
  work too): obstacles are every triangle part between ``low`` and ``high`` above the
  floor (clipped to that slab, projected to the floor plane, rasterised conservatively:
  interiors by cell-centre inclusion, edges by dense sampling, so thin vertical walls are
  never lost); walkable floor is where a downward ray from the slab's top first hits an
  upward-facing face near z = 0 (so the outside of a building, a hole, or the inside of a
  piece of furniture is not walkable);
* or from floor-plan polygons (:meth:`FreeSpace.from_polygons`: a room's floor and the
  footprints placed in it so far, by cell-centre inclusion).

Clearance is the Euclidean distance transform of the free cells (``scipy.ndimage``), in
metres; reachability is its connected components (:meth:`FreeSpace.components`); routes
are least-cost paths on the grid (:func:`least_cost_paths`, ``skimage.graph``).

Since the mesh slab spans every height within ``clearance`` of any camera, a camera at a
point whose planar clearance is ``c`` is at least ``c`` from the mesh in 3D (up to the
grid's rasterisation error, which the planner's ``grid_margin`` absorbs and the exact mesh
check in :mod:`panosuncg.trajectories.validate` verifies).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
import trimesh
from scipy import ndimage
from skimage.graph import MCP_Geometric

from panosuncg.errors import PanosuncgError

__all__ = ["FreeSpace", "compute_free_space", "least_cost_paths"]

# Largest candidate block evaluated at once when rasterising triangle interiors.
_RASTER_CHUNK = 2_000_000


@dataclass(frozen=True)
class FreeSpace:
    """A floor-plan grid. Arrays are indexed ``[row, col]`` = ``[iy, ix]``.

    Attributes:
        x: float64 [W], world x of the cell centres of each column, metres.
        y: float64 [H], world y of the cell centres of each row, metres.
        cell: cell size, metres.
        obstacle: bool [H, W], geometry inside the obstacle band.
        walkable: bool [H, W], floor (found below the band, or inside the room polygon).
        dist: float64 [H, W], distance from each cell centre to the nearest blocked
            (obstacle or non-walkable) cell centre, metres; 0 on blocked cells.
        low, high: the obstacle band, metres above the floor.
    """

    x: np.ndarray
    y: np.ndarray
    cell: float
    obstacle: np.ndarray
    walkable: np.ndarray
    dist: np.ndarray
    low: float
    high: float

    @classmethod
    def from_masks(cls, x: np.ndarray, y: np.ndarray, cell: float, obstacle: np.ndarray, walkable: np.ndarray,
                   low: float, high: float) -> FreeSpace:
        """The grid of cell centres ``x`` [W] x ``y`` [H] with its clearance computed."""
        dist = ndimage.distance_transform_edt(walkable & ~obstacle) * cell
        return cls(x=x, y=y, cell=float(cell), obstacle=obstacle, walkable=walkable, dist=dist,
                   low=float(low), high=float(high))

    @classmethod
    def from_polygons(cls, floor, obstacles, cell: float, low: float, high: float) -> FreeSpace:
        """Free space of a floor polygon with obstacle footprints (shapely geometry or None).

        Cell centres run from ``floor``'s lower bounds + ``cell / 2`` (``np.arange``) to its
        upper bounds; a cell is walkable or an obstacle if its centre lies inside. The grid's
        border is not blocked: a rectangular floor's clearance counts obstacles only.
        """
        x0, y0, x1, y1 = floor.bounds
        x, y = np.arange(x0 + cell / 2, x1, cell), np.arange(y0 + cell / 2, y1, cell)
        X, Y = np.meshgrid(x, y)
        walkable = shapely.contains_xy(floor, X, Y)
        obstacle = np.zeros_like(walkable) if obstacles is None else shapely.contains_xy(obstacles, X, Y)
        return cls.from_masks(x, y, cell, obstacle, walkable, low, high)

    @property
    def shape(self) -> tuple[int, int]:
        return self.dist.shape

    @property
    def origin(self) -> np.ndarray:
        """(2,) world xy of the centre of cell (0, 0), metres."""
        return np.array([self.x[0], self.y[0]])

    @property
    def free(self) -> np.ndarray:
        """bool [H, W]: walkable and not an obstacle."""
        return self.walkable & ~self.obstacle

    def to_grid(self, xy: np.ndarray) -> np.ndarray:
        """World xy [..., 2] -> fractional (row, col) [..., 2]."""
        rc = (np.asarray(xy, dtype=np.float64)[..., :2] - self.origin) / self.cell
        return rc[..., ::-1]

    def nearest_cell(self, xy) -> tuple[int, int]:
        """(row, col) of the cell centre nearest to world xy (2,), clipped to the grid."""
        rc = np.clip(np.rint(self.to_grid(xy)), 0, np.array(self.shape) - 1).astype(int)
        return int(rc[0]), int(rc[1])

    def to_world(self, rc: np.ndarray) -> np.ndarray:
        """Integer (row, col) [..., 2] -> world xy [..., 2] of those cell centres."""
        rc = np.asarray(rc)
        return np.stack([self.x[rc[..., 1]], self.y[rc[..., 0]]], axis=-1)

    def inside(self, polygon) -> np.ndarray:
        """bool [H, W]: cell centres inside a shapely geometry."""
        return shapely.contains_xy(polygon, *self._centres)

    @cached_property
    def _centres(self) -> tuple[np.ndarray, np.ndarray]:
        return np.meshgrid(self.x, self.y)

    def components(self, clearance: float) -> np.ndarray:
        """int [H, W]: 8-connected components of the cells with more than ``clearance`` (m), 0 elsewhere."""
        labels, _ = ndimage.label(self.dist > clearance, structure=np.ones((3, 3)))
        return labels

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


def least_cost_paths(cost: np.ndarray, sources) -> tuple[MCP_Geometric, np.ndarray]:
    """Least-cost paths from ``sources`` (a list of (row, col)) over ``cost`` [H, W] (inf: blocked).

    Returns:
        ``(mcp, costs)``: ``mcp.traceback(cell)`` is the path [(row, col), ...] from a source
        to ``cell``; ``costs`` [H, W] the accumulated cost in cells (inf where unreachable).
    """
    mcp = MCP_Geometric(cost)
    costs, _ = mcp.find_costs(list(sources))
    return mcp, costs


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

    return FreeSpace.from_masks(origin[0] + np.arange(w) * cell, origin[1] + np.arange(h) * cell, cell,
                                obstacle, walkable, low, high)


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
