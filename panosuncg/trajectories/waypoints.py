"""Hand-authored trajectories: a waypoints file, interpolated with the planner's smoother.

JSON::

    {"height": 1.5, "speed": 0.5,
     "waypoints": [{"position": [1.0, 2.0]},
                   {"position": [3.0, 2.0, 1.6], "speed": 0.3},
                   {"position": [3.0, 5.0], "yaw_deg": 90}]}

CSV: a header naming columns among ``x, y, z, yaw_deg, look_at_x, look_at_y,
look_at_z, speed`` (``x`` and ``y`` required), one waypoint per row, empty cells for
"not given".

Per waypoint: ``position`` (x, y[, z]) in world metres, z defaulting to the file's
``height`` (else the middle of the configured height range); optional ``speed`` (m/s,
interpolated along the path; default the file's ``speed``, else the config's);
optional orientation, either ``yaw_deg`` (heading from world +x towards +y,
interpolated) or ``look_at`` (a world point the camera keeps facing, interpolated
between waypoints). Without any, the configured orientation model applies.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from panosuncg import __version__
from panosuncg.errors import PanosuncgError
from panosuncg.scenes.freespace import FreeSpace
from panosuncg.trajectories._mesh import as_mesh
from panosuncg.trajectories.config import TrajectoryConfig
from panosuncg.trajectories.noise import noise_model, noise_seed, noisy_poses
from panosuncg.trajectories.orientation import camera_poses, poses_from_angles, smooth_noise
from panosuncg.trajectories.trajectory import SCHEMA_VERSION, Trajectory
from panosuncg.trajectories.validate import mesh_clearance, validate_trajectory

_CSV_COLUMNS = {"x", "y", "z", "yaw_deg", "look_at_x", "look_at_y", "look_at_z", "speed"}


def read_waypoints(path: str | os.PathLike) -> dict:
    """Parse a waypoints file -> {"position" [M, 3] (nan z = not given), "speed" [M],
    "yaw" [M] rad, "look_at" [M, 3] (nan = not given), "height", "default_speed"}."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PanosuncgError(f"unreadable waypoints file ({exc})", p) from None
    if p.suffix.lower() == ".csv":
        rows, header = _csv_rows(text, p)
    elif p.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise PanosuncgError(f"invalid JSON ({exc})", p) from None
        rows, header = _json_rows(data, p)
    else:
        raise PanosuncgError("waypoints must be a .json or .csv file", p)
    if len(rows) < 2:
        raise PanosuncgError(f"need at least 2 waypoints, got {len(rows)}", p)
    arr = np.asarray(rows, dtype=np.float64)  # x y z yaw lx ly lz speed, nan = missing
    if not np.isfinite(arr[:, :2]).all():
        raise PanosuncgError("every waypoint needs finite x and y", p)
    if (arr[np.isfinite(arr[:, 7]), 7] <= 0).any():
        raise PanosuncgError("speed must be positive", p)
    look = np.isfinite(arr[:, 4:7])
    if (look.any(axis=1) & ~look.all(axis=1)).any():
        raise PanosuncgError("look_at needs all three coordinates", p)
    if np.isfinite(arr[:, 3]).any() and look.any():
        raise PanosuncgError("use either yaw_deg or look_at, not both", p)
    height, speed = header.get("height"), header.get("speed")
    for name, v in (("height", height), ("speed", speed)):
        if v is not None and not (isinstance(v, int | float) and v > 0):
            raise PanosuncgError(f"'{name}' must be a positive number", p)
    return {"position": arr[:, :3], "yaw": np.deg2rad(arr[:, 3]), "look_at": arr[:, 4:7],
            "speed": arr[:, 7], "height": height, "default_speed": speed}


def _num(v, p: Path, what: str) -> float:
    if v is None or v == "":
        return np.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        raise PanosuncgError(f"{what}: not a number: {v!r}", p) from None


def _csv_rows(text: str, p: Path) -> tuple[list, dict]:
    reader = csv.DictReader(line for line in text.splitlines() if line.strip() and not line.startswith("#"))
    cols = {c.strip() for c in reader.fieldnames or []}
    if not {"x", "y"} <= cols or cols - _CSV_COLUMNS:
        raise PanosuncgError(f"CSV header must name x, y and optionally {sorted(_CSV_COLUMNS - {'x', 'y'})}; "
                             f"got {sorted(cols)}", p)
    rows = []
    for i, r in enumerate(reader):
        r = {k.strip(): v for k, v in r.items()}
        rows.append([_num(r.get(c), p, f"row {i + 1} {c}") for c in
                     ("x", "y", "z", "yaw_deg", "look_at_x", "look_at_y", "look_at_z", "speed")])
    return rows, {}


def _json_rows(data, p: Path) -> tuple[list, dict]:
    if not isinstance(data, dict) or not isinstance(data.get("waypoints"), list):
        raise PanosuncgError("JSON waypoints need an object with a 'waypoints' list", p)
    unknown = set(data) - {"waypoints", "height", "speed", "description"}
    if unknown:
        raise PanosuncgError(f"unknown keys {sorted(unknown)}", p)
    rows = []
    for i, w in enumerate(data["waypoints"]):
        where = f"waypoints[{i}]"
        if not isinstance(w, dict) or "position" not in w:
            raise PanosuncgError(f"{where}: needs a 'position' [x, y] or [x, y, z]", p)
        extra = set(w) - {"position", "yaw_deg", "look_at", "speed"}
        if extra:
            raise PanosuncgError(f"{where}: unknown keys {sorted(extra)}", p)
        pos = w["position"]
        if not isinstance(pos, list) or len(pos) not in (2, 3):
            raise PanosuncgError(f"{where}.position: needs 2 or 3 numbers", p)
        look = w.get("look_at")
        if look is not None and (not isinstance(look, list) or len(look) != 3):
            raise PanosuncgError(f"{where}.look_at: needs 3 numbers", p)
        xyz = [_num(v, p, f"{where}.position") for v in pos] + [np.nan] * (3 - len(pos))
        la = [_num(v, p, f"{where}.look_at") for v in look] if look is not None else [np.nan] * 3
        rows.append(xyz + [_num(w.get("yaw_deg"), p, f"{where}.yaw_deg")] + la + [_num(w.get("speed"), p, f"{where}.speed")])
    return rows, {k: data[k] for k in ("height", "speed") if k in data}


def _fill(values: np.ndarray, u: np.ndarray, default: float) -> np.ndarray:
    """Interpolate the finite entries of values [M] (at parameters u [M]) over all waypoints."""
    ok = np.isfinite(values)
    if not ok.any():
        return np.full(len(values), default)
    return np.interp(u, u[ok], values[ok])


def from_waypoints(
    path: str | os.PathLike,
    scene_or_mesh,
    config: TrajectoryConfig | None = None,
    seed: int = 0,
    index: int = 0,
    strict: bool = True,
    free_space: FreeSpace | None = None,
) -> Trajectory:
    """A trajectory through hand-authored waypoints, checked against the scene's mesh.

    The waypoint polyline is smoothed like a planned route (same smoother, same
    distance-field repair), then sampled every ``1 / fps`` s at the interpolated speed.
    Its length follows from the path (``config.frames`` is not imposed).

    Args:
        path: a JSON or CSV waypoints file (format: module docstring).
        scene_or_mesh: Scene, Trimesh, scene directory or mesh file.
        config: fps, default speed and height range, clearance, orientation model, noise.
        seed, index: seed the noisy poses and handheld jitter (as for planned trajectory ``index``).
        strict: raise on violations; otherwise return the trajectory with them listed
            in ``meta["violations"]``.
        free_space: a precomputed free-space grid for this mesh and config.
    Raises:
        PanosuncgError: for a malformed file, or (strict) when a frame comes closer
            than the clearance to the geometry, a segment crosses it, or there is no
            floor below; the message names the first violating frames.
    """
    from panosuncg.trajectories.planner import arc_length, free_space_for, smooth_path

    config = config or TrajectoryConfig()
    mesh, scene_id = as_mesh(scene_or_mesh)
    wp = read_waypoints(path)
    fs = free_space or free_space_for(mesh, config)
    pos = wp["position"].copy()
    u_wp = arc_length(pos[:, :2])
    if u_wp[-1] <= 0:
        raise PanosuncgError("waypoints do not move", path)
    u_wp /= u_wp[-1]
    height = wp["height"] if wp["height"] is not None else float(np.mean(config.height_range))
    pos[:, 2] = np.where(np.isfinite(pos[:, 2]), pos[:, 2], height)

    curve = smooth_path(pos[:, :2], fs, config.clearance + config.grid_margin, config.smoothing, fs.cell / 2)
    s = arc_length(curve)
    u = s / s[-1]
    z = np.interp(u, u_wp, pos[:, 2])
    speed = np.interp(u, u_wp, _fill(wp["speed"], u_wp, wp["default_speed"] or config.speed))
    # Time along the dense curve at the local speed, sampled at the frame rate.
    t = np.concatenate([[0.0], np.cumsum(np.diff(s) / (0.5 * (speed[1:] + speed[:-1])))])
    times = np.arange(int(np.floor(t[-1] * config.fps + 1e-9)) + 1) / config.fps
    if len(times) < 2:
        raise PanosuncgError("waypoint path is shorter than one frame step", path)
    u_f = np.interp(times, t, u)
    points = np.column_stack([np.interp(u_f, u, curve[:, 0]), np.interp(u_f, u, curve[:, 1]), np.interp(u_f, u, z)])

    rng = np.random.default_rng([seed, index])
    if np.isfinite(wp["yaw"]).any():
        ok = np.isfinite(wp["yaw"])
        yaw = np.interp(u_f, u_wp[ok], np.unwrap(wp["yaw"][ok]))
        T_wc = poses_from_angles(points, yaw)
        orientation = "waypoint yaw"
    elif np.isfinite(wp["look_at"]).all(axis=1).any():
        ok = np.isfinite(wp["look_at"]).all(axis=1)
        target = np.column_stack([np.interp(u_f, u_wp[ok], wp["look_at"][ok, k]) for k in range(3)])
        d = target - points
        yaw = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        pitch = np.arctan2(d[:, 2], np.linalg.norm(d[:, :2], axis=1))
        T_wc = poses_from_angles(points, yaw, pitch)
        orientation = "waypoint look_at"
    else:
        T_wc = camera_poses(config, points, smooth_noise(len(points), config.fps, config.jitter_time, rng, 3))
        orientation = config.orientation

    violations = validate_trajectory(mesh, T_wc, config.clearance, config.floor_tolerance)
    if violations and strict:
        first = ", ".join(f"frame {v.frame} ({v.reason}, {v.clearance_m:.3f} m)" for v in violations[:5])
        more = f" and {len(violations) - 5} more" if len(violations) > 5 else ""
        raise PanosuncgError(
            f"{len(violations)} of {len(T_wc)} frames violate the {config.clearance} m clearance: {first}{more}", path
        )
    clearance, _ = mesh_clearance(mesh, T_wc[:, :3, 3])
    nseed = noise_seed(seed, index)
    meta = {
        "schema_version": SCHEMA_VERSION,
        "generator": f"panosuncg.trajectories {__version__}",
        "source": "waypoints",
        "waypoints_file": Path(path).name,
        "scene": scene_id,
        "index": index,
        "seed": int(seed),
        "fps": config.fps,
        "speed": float(np.mean(speed)),
        "frames": len(T_wc),
        "duration_s": float(times[-1]),
        "length_m": float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()),
        "camera_height_m": float(np.mean(points[:, 2])),
        "orientation": orientation,
        "planner": {"method": "waypoints smoothed like planned routes; exact mesh check",
                    "min_clearance_m": float(clearance.min())},
        "config": config.model_dump(mode="json"),
        "noise_model": noise_model(nseed, config.noise_scale),
        "violations": [{"frame": v.frame, "clearance_m": v.clearance_m, "reason": v.reason} for v in violations],
        "warnings": [],
    }
    return Trajectory(times, T_wc, noisy_poses(T_wc, times, nseed, config.noise_scale), meta)
