"""Check any trajectory against the real triangle mesh (not the planner's grid)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh


@dataclass(frozen=True)
class Violation:
    """One frame that breaks the clearance rules.

    Attributes:
        frame: frame index (0-based).
        clearance_m: the camera centre's distance to the nearest triangle (m).
        reason: "clearance" (closer than required), "crossing" (the segment from the
            previous frame passes through geometry) or "no floor" (no floor below the
            camera: outside the building or over a hole).
    """

    frame: int
    clearance_m: float
    reason: str = "clearance"


def mesh_clearance(mesh: trimesh.Trimesh, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact distance from points [N, 3] to the mesh's triangles -> (distance [N] m, closest [N, 3])."""
    closest, dist, _ = trimesh.proximity.closest_point(mesh, np.asarray(points, dtype=np.float64))
    return dist, closest


def crossing_segments(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """bool [N-1]: the segment points[i] -> points[i+1] (both [N, 3]) hits a triangle."""
    d = np.diff(points, axis=0)
    length = np.linalg.norm(d, axis=1)
    moving = length > 1e-9
    hit = np.zeros(len(d), dtype=bool)
    if not moving.any():
        return hit
    origins = points[:-1][moving]
    dirs = d[moving] / length[moving, None]
    locs, ray_idx, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    if len(ray_idx):
        t = np.linalg.norm(locs - origins[ray_idx], axis=1)
        sub = np.zeros(len(origins), dtype=bool)
        sub[ray_idx[t <= length[moving][ray_idx]]] = True
        hit[moving] = sub
    return hit


def floor_below(mesh: trimesh.Trimesh, points: np.ndarray, floor_tolerance: float = 0.05) -> np.ndarray:
    """bool [N]: the first triangle straight below each point [N, 3] faces up and lies near z = 0.

    If no face of the mesh faces up (flipped winding), the orientation is ignored.
    """
    dirs = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    locs, ray_idx, tri_idx = mesh.ray.intersects_location(points, dirs, multiple_hits=False)
    ok = np.zeros(len(points), dtype=bool)
    nz = mesh.face_normals[tri_idx, 2]
    horizontal = nz > 0.7 if (mesh.face_normals[:, 2] > 0.7).any() else np.abs(nz) > 0.7
    near_floor = np.abs(locs[:, 2]) <= floor_tolerance
    ok[ray_idx[horizontal & near_floor]] = True
    return ok


def validate_trajectory(
    mesh: trimesh.Trimesh, T_wc: np.ndarray, clearance: float, floor_tolerance: float = 0.05
) -> list[Violation]:
    """All violations of a trajectory T_wc [N, 4, 4] (world z-up, metres), by frame.

    A frame violates if its camera centre is closer than ``clearance`` (m) to the mesh,
    if the straight segment from the previous frame crosses a triangle, or if there is
    no floor (a horizontal face within ``floor_tolerance`` of z = 0) straight below it.
    Each frame is reported once, with its first reason in that order.
    """
    p = np.asarray(T_wc, dtype=np.float64)[:, :3, 3]
    dist, _ = mesh_clearance(mesh, p)
    reasons: dict[int, str] = {}
    for i in np.nonzero(dist < clearance)[0]:
        reasons[int(i)] = "clearance"
    for i in np.nonzero(crossing_segments(mesh, p))[0] + 1:
        reasons.setdefault(int(i), "crossing")
    for i in np.nonzero(~floor_below(mesh, p, floor_tolerance))[0]:
        reasons.setdefault(int(i), "no floor")
    return [Violation(i, float(dist[i]), reasons[i]) for i in sorted(reasons)]
