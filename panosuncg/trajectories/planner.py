"""Automatic camera trajectories: collision-free with a guaranteed clearance, smooth, reproducible.

Pipeline per trajectory (all from the triangle mesh, :mod:`panosuncg.scenes.freespace`):

1. free space at camera height, with the cells at least ``clearance + grid_margin``
   from any blocked cell as the *safe* set;
2. rooms: a watershed of the clearance map, regions merged unless separated by a
   narrow saddle (a door); adjacent rooms share a door cell;
3. a route of shortest-path legs (``skimage.graph.MCP_Geometric``, cost rising near
   obstacles so paths keep to the middle) from a start spread away from earlier
   starts, either through a door into a neighbouring room or into free directions,
   chained until it is long enough;
4. Gaussian smoothing into a continuous curve, blended back towards the (safe) grid
   route wherever the curve would come closer than the threshold (check and repair
   on the distance field);
5. constant-speed resampling (``speed / fps`` between frames), the orientation
   model, an exact check of every frame and segment against the mesh (with a local
   push-out repair if the grid's rasterisation error shows), and the IMU-bias noisy
   poses.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import trimesh
from scipy import ndimage
from scipy.ndimage import gaussian_filter1d

from panosuncg import __version__
from panosuncg.errors import PanosuncgError
from panosuncg.scenes.freespace import FreeSpace, compute_free_space, least_cost_paths
from panosuncg.trajectories._mesh import as_mesh
from panosuncg.trajectories.config import TrajectoryConfig
from panosuncg.trajectories.noise import noise_model, noise_seed, noisy_poses
from panosuncg.trajectories.orientation import camera_poses, smooth_noise
from panosuncg.trajectories.trajectory import SCHEMA_VERSION, Trajectory
from panosuncg.trajectories.validate import mesh_clearance, validate_trajectory

log = logging.getLogger(__name__)

_ATTEMPTS = 8  # starts tried per trajectory before giving up
_EXACT_EPS = 0.005  # push-out target beyond the clearance (m)
_GOAL_TRIES = 24  # goal candidates whose paths are checked for retracing


def free_space_for(mesh: trimesh.Trimesh, config: TrajectoryConfig) -> FreeSpace:
    """The free-space grid the planner uses for ``config``."""
    return compute_free_space(
        mesh, config.cell_size, config.obstacle_low, config.obstacle_high, config.floor_tolerance
    )


# Above this many triangles the planner works on a vertex-clustered copy of the mesh: 1M took
# 0.85 GB and about 35 s to plan one trajectory (bench/bench_import.py --plan).
PLAN_TRIANGLES = 2_000_000


def simplify_for_planning(mesh: trimesh.Trimesh, max_triangles: int | None = None,
                          cell: float = 0.01) -> tuple[trimesh.Trimesh, float]:
    """``(mesh, error_m)``: ``mesh`` itself if small enough, else a vertex-clustered copy.

    Vertices are merged per cube of side ``cell`` (grown by 1.25 until at most ``max_triangles``
    remain) into their mean, so no surface moves by more than ``error_m`` = cell * sqrt(3);
    the caller adds that to the clearance. Faces that collapse are dropped.
    ``max_triangles`` defaults to :data:`PLAN_TRIANGLES`.
    """
    max_triangles = PLAN_TRIANGLES if max_triangles is None else max_triangles
    if len(mesh.faces) <= max_triangles:
        return mesh, 0.0
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    while True:
        key = np.floor((v - v.min(0)) / cell).astype(np.int64)
        _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        inv = inv.ravel()
        g = inv[f]
        g = g[(g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])]
        if len(g):  # drop duplicates, keeping each face's winding (its orientation marks the floor)
            g = g[np.sort(np.unique(np.sort(g, axis=1), axis=0, return_index=True)[1])]
        if len(g) <= max_triangles:
            break
        cell *= 1.25
    centre = np.stack([np.bincount(inv, weights=v[:, k], minlength=len(counts)) for k in range(3)], axis=1)
    out = trimesh.Trimesh(centre / counts[:, None], g, process=False)
    return out, float(cell * np.sqrt(3.0))


def plan_trajectories(
    scene_or_mesh, count: int, seed: int, config: TrajectoryConfig | None = None
) -> list[Trajectory]:
    """Plan ``count`` diverse trajectories in a scene.

    Args:
        scene_or_mesh: a ``panosuncg.scenes.Scene``, a ``trimesh.Trimesh`` (world z-up,
            metres, floor at z = 0), a scene directory or a mesh file.
        count: number of trajectories.
        seed: the same seed gives the same trajectories.
        config: planner settings (defaults: :class:`TrajectoryConfig`).
    Returns:
        Trajectories of ``config.frames`` frames each (shorter, with a warning in
        ``meta["warnings"]`` and the log, only where the free space is too small).
    Raises:
        PanosuncgError: if the scene has no free space with the clearance, or a
            trajectory of at least ``config.min_frames`` frames cannot be planned.
    """
    if count < 1:
        raise PanosuncgError(f"count must be at least 1, got {count}")
    config = config or TrajectoryConfig()
    mesh, scene_id = as_mesh(scene_or_mesh)
    planner = Planner(mesh, config)
    return planner.plan(count, seed, scene_id)


def smooth_path(
    xy: np.ndarray, fs: FreeSpace, threshold: float, sigma: float, ds: float, iterations: int = 25
) -> np.ndarray:
    """Smooth a planar polyline [M, 2] (m) into a dense curve [K, 2] sampled every ``ds``.

    The polyline is resampled by arc length and Gaussian-smoothed (``sigma`` m). Where
    the curve's clearance on ``fs`` drops below ``threshold`` (a smoothed corner cut
    into an obstacle), it is pushed up the clearance gradient by a smooth displacement,
    repeatedly. What still falls short is blended smoothly back towards the polyline,
    so the curve is never closer to obstacles than the polyline itself.
    """
    raw = resample_polyline(xy, ds)
    if sigma <= 0 or len(raw) < 3:
        return raw
    s = sigma / ds
    curve = _smooth_keep_ends(raw, s)
    for _ in range(iterations):
        short = np.clip(threshold + 0.25 * fs.cell - fs.distance_at(curve), 0.0, None)
        if not (short > 0.25 * fs.cell).any():
            break
        push = short[:, None] * fs.gradient_at(curve)
        curve = curve + 2.0 * gaussian_filter1d(push, max(s / 3, 1.0), axis=0, mode="nearest")
    raw_ok = fs.distance_at(raw) >= threshold
    alpha = np.ones(len(raw))
    smooth = curve
    for _ in range(iterations):
        bad = (fs.distance_at(curve) < threshold) & raw_ok
        if not bad.any():
            break
        zone = ndimage.binary_dilation(bad, iterations=max(1, int(round(s))))
        w = gaussian_filter1d(zone.astype(float), max(s / 2, 1.0))
        alpha *= 1.0 - np.maximum(w / w.max(), zone)
        curve = raw + alpha[:, None] * (smooth - raw)
    return curve


def _smooth_keep_ends(x: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing [K, D] along axis 0, padded by point reflection about each end,
    which keeps the end points and the end tangents (no hook at the ends)."""
    pad = min(int(np.ceil(4 * sigma)), len(x) - 1)
    head = 2 * x[0] - x[pad:0:-1]
    tail = 2 * x[-1] - x[-2:-pad - 2:-1]
    y = gaussian_filter1d(np.concatenate([head, x, tail]), sigma, axis=0, mode="nearest")
    return y[pad:pad + len(x)]


def resample_polyline(xy: np.ndarray, ds: float) -> np.ndarray:
    """Points [K, D] every ``ds`` along a polyline [M, D] (first and last point kept)."""
    xy = np.asarray(xy, dtype=np.float64)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-12])
    xy = xy[keep]
    if len(xy) < 2:
        return xy
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    n = max(int(np.ceil(s[-1] / ds)), 1) + 1
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, xy[:, k]) for k in range(xy.shape[1])])


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length [K] of a polyline [K, D]."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def constant_speed(curve: np.ndarray, step: float, frames: int) -> np.ndarray:
    """Points every ``step`` (m) along the dense curve [K, D], at most ``frames`` of them."""
    s = arc_length(curve)
    n = min(frames, int(np.floor(s[-1] / step + 1e-9)) + 1)
    t = np.arange(n) * step
    return np.column_stack([np.interp(t, s, curve[:, k]) for k in range(curve.shape[1])])


def turn_angles(points: np.ndarray) -> np.ndarray:
    """Change of planar travel direction [N-2] (rad, in [0, pi]) between consecutive steps of points [N, >=2]."""
    d = np.diff(points[:, :2], axis=0)
    a = np.arctan2(d[:, 1], d[:, 0])
    return np.abs(np.angle(np.exp(1j * np.diff(a))))


def push_out(mesh: trimesh.Trimesh, points: np.ndarray, clearance: float, iterations: int = 4) -> np.ndarray:
    """Move points [K, 3] horizontally away from the mesh until each is ``clearance`` from it (exact)."""
    p = points.copy()
    for _ in range(iterations):
        d, closest = mesh_clearance(mesh, p)
        bad = d < clearance + _EXACT_EPS
        if not bad.any():
            break
        v = p[bad, :2] - closest[bad, :2]
        n = np.linalg.norm(v, axis=1, keepdims=True)
        ok = n[:, 0] > 1e-9
        idx = np.nonzero(bad)[0][ok]
        p[idx, :2] += v[ok] / n[ok] * (clearance + 2 * _EXACT_EPS - d[idx])[:, None]
    return p


def _join_legs(route: np.ndarray, path: np.ndarray, last_leg: int) -> np.ndarray:
    """Append grid path [P, 2] (starting at route[-1]) to route [R, 2] without doubling back:
    where the new leg returns along the previous one (out of a dead end, say), the
    largest loop between cells at most 3 apart, ``route[last_leg:]`` and the new leg,
    is cut out (the smoother and the checks that follow see the short straight joint)."""
    gap = np.abs(route[last_leg:, None, :] - path[None, :, :]).max(axis=2)  # Chebyshev, cells
    i, j = np.nonzero(gap <= 3)
    i = i + last_leg
    back = len(route) - 1 - i
    loop = (back > 3) & (j > 3)  # near the joint itself everything is close
    if not loop.any():
        return np.concatenate([route, path[1:]])
    k = int(np.argmax(np.where(loop, back + j, -1)))
    return np.concatenate([route[: i[k] + 1], path[j[k] + 1:]])


def free_space_regions(dist: np.ndarray, safe: np.ndarray, cell: float, merge: float):
    """Rooms of the safe free space: a watershed of the clearance, narrow saddles kept as doors.

    Args:
        dist: clearance map [H, W] (m); safe: bool [H, W]; cell: m; merge: regions merge
            when their saddle reaches ``merge`` x the smaller of their two peaks.
    Returns:
        (labels int [H, W] with 0 outside ``safe``, doors: list of (a, b, (row, col))
        for adjacent rooms a < b, the cell of the widest passage between them).
    """
    from skimage.feature import peak_local_max
    from skimage.segmentation import watershed

    comp, _ = ndimage.label(safe, structure=np.ones((3, 3)))
    peaks = peak_local_max(dist, min_distance=max(1, int(0.5 / cell)), labels=comp, exclude_border=False)
    markers = np.zeros(dist.shape, dtype=np.int64)
    markers[tuple(peaks.T)] = np.arange(1, len(peaks) + 1)
    # Components without a peak (plateaus) still get a marker.
    missing = np.setdiff1d(np.arange(1, comp.max() + 1), comp[markers > 0])
    for j, c in enumerate(missing):
        markers[tuple(np.argwhere(comp == c)[0])] = len(peaks) + 1 + j
    labels = watershed(-dist, markers, mask=safe)

    n = int(labels.max())
    peak = np.asarray(ndimage.maximum(dist, labels, index=np.arange(1, n + 1)))
    parent = np.arange(n + 1)

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    top = np.concatenate([[0.0], peak])
    for a, b, sad, _ in sorted(_saddles(labels, dist), key=lambda x: -x[2]):
        ra, rb = find(a), find(b)
        if ra != rb and sad >= merge * min(top[ra], top[rb]):
            parent[rb] = ra
            top[ra] = max(top[ra], top[rb])
    roots = np.array([find(i) for i in range(n + 1)])
    _, relabel = np.unique(roots, return_inverse=True)  # root 0 (background) stays 0
    labels = relabel[labels]
    doors = [(a, b, rc) for a, b, _, rc in _saddles(labels, dist)]
    return labels, doors


def _saddles(labels: np.ndarray, dist: np.ndarray):
    """For each pair of 4-adjacent labels a < b: (a, b, saddle clearance, (row, col) of it)."""
    out = []
    h, w = labels.shape
    rows, cols = np.mgrid[0:h, 0:w]
    for sl_a, sl_b in (((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
                       ((slice(None, -1), slice(None)), (slice(1, None), slice(None)))):
        la, lb = labels[sl_a], labels[sl_b]
        m = (la != lb) & (la > 0) & (lb > 0)
        a, b = np.minimum(la[m], lb[m]), np.maximum(la[m], lb[m])
        out.append((a, b, np.minimum(dist[sl_a][m], dist[sl_b][m]), rows[sl_a][m], cols[sl_a][m]))
    a, b, v, r, c = (np.concatenate(x) for x in zip(*out, strict=True))
    result = []
    if len(a) == 0:
        return result
    key = a * (labels.max() + 1) + b
    order = np.lexsort((-v, key))
    key, first = np.unique(key[order], return_index=True)
    for i in order[first]:
        result.append((int(a[i]), int(b[i]), float(v[i]), (int(r[i]), int(c[i]))))
    return result


class Planner:
    """Trajectory planning in one scene: the free space and its rooms are computed once."""

    def __init__(self, mesh: trimesh.Trimesh, config: TrajectoryConfig, free_space: FreeSpace | None = None):
        self.mesh = mesh
        self.config = config
        self.fs = free_space or free_space_for(mesh, config)
        self.threshold = config.clearance + config.grid_margin
        self.safe = self.fs.dist >= self.threshold
        if not self.safe.any():
            most = self.fs.dist.max() - config.grid_margin
            raise PanosuncgError(
                f"no free space with {config.clearance} m clearance at camera height "
                f"(largest clearance found: {self.fs.dist.max():.2f} m); relax it with --clearance "
                + (f"{max(0.0, most - 0.01):.2f} or less" if most > 0.02 else "(the scene may not enclose any space)")
            )
        c, dist = config.centre_distance, self.fs.dist
        self.cost = np.where(
            self.safe, 1.0 + config.centre_weight * np.clip((c - dist) / c, 0.0, 1.0) ** 2, np.inf
        )
        self.regions, self.doors = free_space_regions(dist, self.safe, self.fs.cell, config.region_merge)
        area = np.bincount(self.regions.ravel())[1:] * self.fs.cell**2
        self.length = (config.frames - 1) * config.step  # target length (m)
        # Starting rooms: big enough to walk in (a pocket of a few cells is not), largest first.
        order = np.argsort(-area, kind="stable")
        self.rooms = [int(i) + 1 for i in order if area[i] >= max(0.25, 0.3 * self.length)]
        self.rooms = self.rooms or [int(order[0]) + 1]
        self.taken = np.zeros(self.fs.shape, dtype=bool)  # cells of trajectories planned so far
        self._longest, self._bent, self._unsafe = 0, 0, 0  # of the attempts: for the failure message

    # -- public -------------------------------------------------------------------
    def plan(self, count: int, seed: int, scene_id: str | None = None,
             on_trajectory: Callable[[int, Trajectory], None] | None = None) -> list[Trajectory]:
        """``count`` trajectories (``on_trajectory(k, traj)`` is called as each is planned)."""
        cfg = self.config
        rng = np.random.default_rng(seed)
        n_door = round(count * cfg.door_fraction) if self.doors else 0
        door_slots = {int((j + 0.5) * count / n_door) for j in range(n_door)} if n_door else set()
        door_order = list(rng.permutation(len(self.doors))) if self.doors else []
        room_order = list(np.roll(self.rooms, -int(rng.integers(len(self.rooms))))) if self.rooms else []
        starts: list[np.ndarray] = []
        out = []
        n_room = 0
        for k in range(count):
            through_door = k in door_slots
            traj = None
            for attempt in range(_ATTEMPTS):
                if traj is not None and len(traj) == cfg.frames:
                    break
                if through_door:
                    a, b, rc = self.doors[door_order[(len(starts) + attempt) % len(door_order)]]
                    if rng.random() < 0.5:
                        a, b = b, a
                    start, goal = self._door_endpoints(a, b, rc, rng)
                else:
                    room = room_order[(n_room + attempt) % len(room_order)] if room_order else None
                    start, goal = self._room_start(room, starts, rng), None
                t = self._make(k, seed, start, goal, rng, scene_id, through_door)
                if t is not None and (traj is None or len(t) > len(traj)):
                    traj = t
            if traj is None:
                raise PanosuncgError(self._failure(k))
            for w in traj.meta["warnings"]:
                log.warning(w)
            n_room += not through_door
            starts.append(traj.positions[0, :2])
            rc = np.rint(self.fs.to_grid(traj.positions)).astype(int)
            self.taken[rc[:, 0], rc[:, 1]] = True
            out.append(traj)
            if on_trajectory is not None:
                on_trajectory(k, traj)
        return out

    def _failure(self, k: int) -> str:
        """Why trajectory ``k`` could not be planned: the binding limit and the options that relax it."""
        cfg, fs = self.config, self.fs
        need = (cfg.min_frames - 1) * cfg.step
        labels, n = ndimage.label(self.safe)
        sizes = np.bincount(labels.ravel())[1:]
        big = labels == (int(np.argmax(sizes)) + 1)
        # the longest shortest path inside the largest free region (two sweeps of a geodesic distance)
        cost = np.where(big, 1.0, np.inf)
        far = tuple(np.argwhere(big)[0])
        for _ in range(2):
            _, d = least_cost_paths(cost, [far])
            d = np.where(np.isfinite(d), d, -1.0)
            far = np.unravel_index(int(np.argmax(d)), d.shape)
        span = float(d.max()) * fs.cell
        head = (f"could not plan trajectory {k} of at least {cfg.min_frames} frames after {_ATTEMPTS} attempts: "
                f"it needs a path of (min_frames - 1) x speed / fps = {cfg.min_frames - 1} x {cfg.speed:g} / "
                f"{cfg.fps:g} = {need:.2f} m keeping {cfg.clearance:g} m clearance")
        where = (f"; the free space at that clearance is {sizes.max() * fs.cell**2:.2f} m2, its longest path "
                 f"{span:.2f} m; the longest attempt reached {max(self._longest - 1, 0) * cfg.step:.2f} m")
        if span < need:
            why = "binding limit: path length (the free space is shorter than the path)"
        elif self._bent:
            why = (f"binding limit: bends (attempts were cut at a turn tighter than min_turn_radius "
                   f"{cfg.min_turn_radius:g} m)")
        else:
            why = "binding limit: clearance (attempts came closer than the clearance to the mesh)"
        relax = ("relax with --min-frames N (or --frames), --speed (m/s), --fps, --clearance (m), "
                 "or min_turn_radius in --config; e.g. "
                 f"--speed {max(0.05, cfg.speed * min(0.4, 0.8 * span / need)):.2f} "
                 f"--clearance {max(0.1, cfg.clearance - 0.1):.2f}")
        return f"{head}{where}; {why}; {relax}"

    # -- starts and goals ---------------------------------------------------------
    def _room_start(self, room: int | None, starts: list[np.ndarray], rng: np.random.Generator) -> tuple:
        cells = np.argwhere(self.regions == room) if room is not None else np.argwhere(self.safe)
        cand = cells[rng.choice(len(cells), size=min(len(cells), 256), replace=False)]
        # Away from earlier starts and paths, and not hugging a wall.
        score = 2.0 * np.minimum(self.fs.dist[tuple(cand.T)], 1.0)
        if self.taken.any():
            d_taken = ndimage.distance_transform_edt(~self.taken) * self.fs.cell
            score += np.minimum(d_taken[tuple(cand.T)], 1.5)
        if starts:
            xy = self.fs.to_world(cand)
            score += np.min(np.linalg.norm(xy[:, None] - np.asarray(starts)[None], axis=2), axis=1)
        return tuple(cand[int(np.argmax(score))])

    def _door_endpoints(self, a: int, b: int, door: tuple, rng: np.random.Generator) -> tuple:
        """A start in room a and a goal in room b, about half the length either side of the door."""
        g = self._geodesic(door, radius=self.length * 1.5)
        L = self.length

        def pick(room: int, lo: float, hi: float) -> tuple:
            inroom = (self.regions == room) & np.isfinite(g)
            band = inroom & (g >= lo) & (g <= hi)
            if not band.any():
                far = g[inroom].max() if inroom.any() else 0.0
                band = inroom & (g >= 0.8 * far)
            if not band.any():
                return door
            roomy = band & (self.fs.dist >= np.percentile(self.fs.dist[band], 60))
            cells = np.argwhere(roomy)
            return tuple(cells[rng.integers(len(cells))])

        return pick(a, 0.35 * L, 0.55 * L), pick(b, 0.6 * L, 0.9 * L)

    # -- shortest paths -------------------------------------------------------------
    def _window(self, centre: tuple, radius_m: float, extra: tuple | None = None) -> tuple[slice, slice]:
        r = int(np.ceil(radius_m / self.fs.cell)) + 2
        pts = np.array([centre] + ([extra] if extra is not None else []))
        lo = np.maximum(pts.min(axis=0) - r, 0)
        hi = np.minimum(pts.max(axis=0) + r + 1, self.fs.shape)
        return slice(int(lo[0]), int(hi[0])), slice(int(lo[1]), int(hi[1]))

    def _geodesic(self, start: tuple, radius: float) -> np.ndarray:
        """Path cost to every cell (m, >= the metric geodesic), inf beyond ``radius`` or unreachable."""
        win = self._window(start, radius)
        sub = (start[0] - win[0].start, start[1] - win[1].start)
        _, costs = least_cost_paths(self.cost[win], [sub])
        g = np.full(self.fs.shape, np.inf)
        g[win] = costs * self.fs.cell
        return g

    def _route(self, start: tuple, goal: tuple | None, rng: np.random.Generator) -> np.ndarray:
        """Grid cells [M, 2] of a chain of shortest-path legs from ``start``, long enough for a trajectory.

        Each new leg may not start by going back the way the last one came (its last
        0.5 m, widened, is blocked unless that leaves nowhere to go), so legs join
        without U-turns.
        """
        cfg, cell = self.config, self.fs.cell
        # Long enough that the trajectory ends well before the route's own (unsmoothed) end.
        need = self.length * 1.1 + 4 * cfg.smoothing + 0.5
        route = np.array([start])
        visited = np.zeros(self.fs.shape, dtype=bool)
        length, cur, last_leg = 0.0, start, 0
        for _ in range(cfg.max_legs):
            remaining = need - length
            win = self._window(cur, remaining * 1.2 + 1.0, goal)
            off = np.array([win[0].start, win[1].start])
            here = tuple(np.asarray(cur) - off)
            mcp, costs = self._leg_costs(self.cost[win], here, route - off)
            if goal is None:
                heading = route[-1] - route[-int(0.5 / cell) - 1] if len(route) > int(0.5 / cell) else None
                cands = self._goal_candidates(costs * cell, visited[win], self.taken[win], self.fs.dist[win],
                                              remaining, np.asarray(here), heading, rng)
                if cands is None:
                    break
                path = self._least_retracing(mcp, cands, visited[win], self.taken[win], here) + off
            elif np.isfinite(costs[tuple(np.asarray(goal) - off)]):
                path = np.asarray(mcp.traceback(tuple(np.asarray(goal) - off))) + off
            else:
                break
            if len(path) < 2:
                break
            joined = _join_legs(route, path, last_leg)
            last_leg = min(len(route) - 1, len(joined) - 1)
            route = joined
            visited[tuple(path.T)] = True
            length = float(np.linalg.norm(np.diff(route, axis=0), axis=1).sum()) * cell
            cur, goal = tuple(path[-1]), None
            if length >= need:
                break
        return route

    def _leg_costs(self, cost: np.ndarray, here: tuple, route: np.ndarray):
        """(MCP, cumulative costs) from ``here`` in a window, with the route's tail behind blocked."""
        n_tail = int(0.5 / self.fs.cell)
        if len(route) > 2:
            tail = route[-n_tail - 1:-1]
            # Skip the tail's first 5 cells so the block, widened by 3, leaves room to turn.
            tail = tail[((tail >= 0) & (tail < cost.shape)).all(axis=1)
                        & (((tail - np.asarray(here)) ** 2).sum(axis=1) > 25)]
            behind = np.zeros(cost.shape, dtype=bool)
            behind[tuple(tail.T)] = True
            behind = ndimage.binary_dilation(behind, iterations=3)
            mcp, costs = least_cost_paths(np.where(behind, np.inf, cost), [here])
            if (np.isfinite(costs).sum()) * self.fs.cell**2 > 0.5:  # somewhere to go ahead
                return mcp, costs
        return least_cost_paths(cost, [here])

    def _goal_candidates(self, g: np.ndarray, visited: np.ndarray, taken: np.ndarray, dist: np.ndarray,
                         remaining: float, cur: np.ndarray, heading: np.ndarray | None,
                         rng: np.random.Generator):
        """Goal cells [K, 2] in a window, best first (the best ones shuffled): far along the
        paths (up to ``remaining``), away from this route's cells (``visited``) and, less
        so, earlier trajectories' (``taken``), ahead of the ``heading`` (row, col), and
        in the open (clearance ``dist``) rather than in pockets."""
        reach = np.isfinite(g) & (g > 2 * self.fs.cell)
        if not reach.any():
            return None
        if (reach & (dist >= self.threshold + 0.15)).any():
            reach &= dist >= self.threshold + 0.15
        score = np.minimum(g, remaining) / remaining
        for mask, weight in ((visited, 0.5), (taken, 0.25)):
            if mask.any():
                d = ndimage.distance_transform_edt(~mask) * self.fs.cell
                score = score + weight * np.minimum(d, remaining) / remaining
        ahead = np.ones(g.shape, dtype=bool)
        if heading is not None and np.linalg.norm(heading) > 0:
            rows, cols = np.indices(g.shape)
            v = np.stack([rows - cur[0], cols - cur[1]], axis=-1).astype(float)
            cos = (v @ heading) / np.maximum(np.linalg.norm(v, axis=-1) * np.linalg.norm(heading), 1e-9)
            score = score + 0.5 * cos
            ahead = cos >= 0.0
        score = np.where(reach, score, -np.inf)
        # Best ahead, then best anywhere, then the rest by score.
        groups = []
        for mask in (ahead & reach, reach):
            if mask.any():
                best = mask & (score >= 0.9 * score[mask].max())
                cells = np.argwhere(best)
                groups.append(cells[rng.permutation(len(cells))][: _GOAL_TRIES // 3])
        rest = np.argwhere(reach & (score < 0.9 * score.max()))
        groups.append(rest[np.argsort(-score[tuple(rest.T)], kind="stable")][: _GOAL_TRIES // 3])
        return np.concatenate(groups)

    @staticmethod
    def _least_retracing(mcp, cands: np.ndarray, visited: np.ndarray, taken: np.ndarray, here: tuple) -> np.ndarray:
        """The first candidate's path that stays off the route so far and mostly off earlier
        trajectories (else the one that overlaps least)."""
        rows, cols = np.indices(visited.shape)
        away = (rows - here[0]) ** 2 + (cols - here[1]) ** 2 > 64
        near_self = ndimage.binary_dilation(visited, iterations=6) & away
        near_other = ndimage.binary_dilation(taken, iterations=6) if taken.any() else taken
        best, best_cost = None, np.inf
        for c in cands:
            path = tuple(np.asarray(mcp.traceback(tuple(c))).T)
            own, other = near_self[path].mean(), near_other[path].mean()
            if own < 0.2 and other < 0.5:
                return np.stack(path, axis=1)
            if own + 0.5 * other < best_cost:
                best, best_cost = np.stack(path, axis=1), own + 0.5 * other
        return best

    # -- one trajectory ------------------------------------------------------------------
    def _make(self, k: int, seed: int, start: tuple, goal: tuple | None, rng: np.random.Generator,
              scene_id: str | None, through_door: bool) -> Trajectory | None:
        """One trajectory from ``start``, or None. It is cut short before a bend tighter than
        ``min_turn_radius`` (the caller prefers full-length attempts); None if that leaves
        fewer than ``min_frames`` frames or a frame fails the exact mesh check even after repair."""
        cfg, fs = self.config, self.fs
        cells = self._route(start, goal, rng)
        curve = smooth_path(fs.to_world(cells), fs, self.threshold, cfg.smoothing, fs.cell / 2)
        height = float(rng.uniform(*cfg.height_range))
        dense = np.column_stack([curve, np.full(len(curve), height)])
        # Orientation noise is drawn for every attempt so the stream does not depend on the model.
        jitter = smooth_noise(cfg.frames, cfg.fps, cfg.jitter_time, rng, 3)
        points = self._frames(dense)
        if points is None:
            return None
        T_wc = camera_poses(cfg, points, jitter[: len(points)])
        repaired = False
        if validate_trajectory(self.mesh, T_wc, cfg.clearance, cfg.floor_tolerance):
            lift = 3 * cfg.jitter_height if cfg.orientation == "handheld" else 0.0
            points = self._frames(push_out(self.mesh, dense, cfg.clearance + lift))
            if points is None:
                return None
            T_wc = camera_poses(cfg, points, jitter[: len(points)])
            repaired = True
            violations = validate_trajectory(self.mesh, T_wc, cfg.clearance, cfg.floor_tolerance)
            if violations:
                log.debug("trajectory %d: %d violations after repair; trying another start", k, len(violations))
                return None
        return self._finish(k, seed, T_wc, height, scene_id, through_door, repaired)

    def _frames(self, dense: np.ndarray) -> np.ndarray | None:
        """Constant-speed frame positions [N, 3] along a dense curve, cut before the first bend
        tighter than the configured radius; None if fewer than ``min_frames`` remain."""
        cfg = self.config
        points = constant_speed(dense, cfg.step, cfg.frames)
        sharp = np.nonzero(turn_angles(points) > cfg.max_turn)[0]
        if len(sharp):
            points = points[: sharp[0] + 2]
        self._longest = max(self._longest, len(points))
        if len(points) < cfg.min_frames:
            self._bent += bool(len(sharp))
            return None
        return points

    def _finish(self, k, seed, T_wc, height, scene_id, through_door, repaired) -> Trajectory:
        cfg = self.config
        n = len(T_wc)
        t = np.arange(n) / cfg.fps
        nseed = noise_seed(seed, k)
        warnings = []
        if n < cfg.frames:
            warnings.append(f"trajectory {k}: only {n} of {cfg.frames} frames fit in the free space "
                            f"with {cfg.clearance} m clearance")
        rc = np.rint(self.fs.to_grid(T_wc[:, :3, 3])).astype(int)
        rc = np.clip(rc, 0, np.array(self.fs.shape) - 1)
        labels = self.regions[rc[:, 0], rc[:, 1]]
        rooms = [int(x) for x in dict.fromkeys(labels[labels > 0].tolist())]
        clearance, _ = mesh_clearance(self.mesh, T_wc[:, :3, 3])
        meta = {
            "schema_version": SCHEMA_VERSION,
            "generator": f"panosuncg.trajectories {__version__}",
            "source": "planned",
            "scene": scene_id,
            "index": k,
            "seed": int(seed),
            "fps": cfg.fps,
            "speed": cfg.speed,
            "frames": n,
            "duration_s": (n - 1) / cfg.fps,
            "length_m": float(np.linalg.norm(np.diff(T_wc[:, :3, 3], axis=0), axis=1).sum()),
            "camera_height_m": height,
            "orientation": cfg.orientation,
            "planner": {
                "method": "free-space grid from the mesh; skimage.graph.MCP_Geometric legs; "
                          "Gaussian smoothing with distance-field repair; exact mesh check",
                "through_door": through_door,
                "rooms_visited": rooms,
                "crosses_door": len(rooms) > 1,
                "min_clearance_m": float(clearance.min()),
                "mesh_repair": repaired,
            },
            "config": cfg.model_dump(mode="json"),
            "noise_model": noise_model(nseed, cfg.noise_scale),
            "warnings": warnings,
        }
        return Trajectory(t, T_wc, noisy_poses(T_wc, t, nseed, cfg.noise_scale), meta)
