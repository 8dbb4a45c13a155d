"""Trajectories: clearance and collisions measured independently against the triangles,
speed bounds, TUM files in evo, determinism, the IMU bias drift model, waypoints, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation
from trimesh.ray.ray_triangle import RayMeshIntersector

from panosuncg.cli import main
from panosuncg.errors import PanosuncgError
from panosuncg.geometry.poses import read_tum
from panosuncg.testing import box_rooms
from panosuncg.trajectories import (
    TrajectoryConfig,
    load_trajectory,
    noisy_poses,
    plan_trajectories,
    plot_trajectories,
    save_trajectory,
    simulate_imu,
    validate_trajectory,
)
from panosuncg.trajectories.noise import ACCEL_BIAS, GYRO_BIAS, bias_vectors
from panosuncg.trajectories.orientation import poses_from_angles
from panosuncg.trajectories.planner import turn_angles
from panosuncg.trajectories.waypoints import from_waypoints

EXAMPLES = Path(__file__).resolve().parents[2] / "trajectories"


# ---------------------------------------------------------------- independent measurements


def brute_clearance(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Exact point-to-mesh distance, testing every triangle whose bounding box is not
    farther than the nearest box's far corner (a superset of the nearest): no spatial index."""
    tri = mesh.triangles
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    out = np.empty(len(points))
    for i, p in enumerate(points):
        near = np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0), axis=1)  # box distance <= true
        far = np.linalg.norm(np.maximum(np.abs(lo - p), np.abs(hi - p)), axis=1)  # box far corner >= true
        cand = near <= far.min()
        cp = trimesh.triangles.closest_point(tri[cand], np.tile(p, (int(cand.sum()), 1)))
        out[i] = np.linalg.norm(cp - p, axis=1).min()
    return out


def segments_hit(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """bool [N-1]: a segment between consecutive points hits a triangle (pure-numpy ray test, no Embree)."""
    d = np.diff(points, axis=0)
    length = np.linalg.norm(d, axis=1)
    locs, idx, _ = RayMeshIntersector(mesh).intersects_location(points[:-1], d / length[:, None])
    hit = np.zeros(len(d), dtype=bool)
    t = np.linalg.norm(locs - points[:-1][idx], axis=1)
    hit[idx[t <= length[idx]]] = True
    return hit


def yaw_of(T: np.ndarray) -> np.ndarray:
    fwd = T[:, :3, 2]
    return np.unwrap(np.arctan2(fwd[:, 1], fwd[:, 0]))


def rotation_angles(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(Rotation.from_matrix(np.swapaxes(R_a, -1, -2) @ R_b).as_rotvec(), axis=1)


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def two_rooms() -> trimesh.Trimesh:
    return box_rooms(2, 1)


@pytest.fixture(scope="module")
def four_rooms() -> trimesh.Trimesh:
    return box_rooms(2, 2)


@pytest.fixture(scope="module")
def planned(four_rooms):
    return plan_trajectories(four_rooms, 5, seed=7)


def open_surface_rooms() -> trimesh.Trimesh:
    """Like an imported mesh: zero-thickness planes (floor, walls with a door gap), no solids."""
    def quad(a, b, c, d):
        return trimesh.Trimesh([a, b, c, d], [[0, 1, 2], [0, 2, 3]], process=False)

    h = 2.5
    parts = [quad((0, 0, 0), (8, 0, 0), (8, 4, 0), (0, 4, 0))]  # floor, facing up
    for (x0, y0), (x1, y1) in [((0, 0), (8, 0)), ((8, 0), (8, 4)), ((8, 4), (0, 4)), ((0, 4), (0, 0)),
                               ((4, 0), (4, 1.55)), ((4, 2.45), (4, 4))]:
        parts.append(quad((x0, y0, 0), (x1, y1, 0), (x1, y1, h), (x0, y0, h)))
    parts.append(quad((4, 1.55, 2.05), (4, 2.45, 2.05), (4, 2.45, h), (4, 1.55, h)))  # lintel
    return trimesh.util.concatenate(parts)


# ---------------------------------------------------------------- clearance and collisions


@pytest.mark.parametrize("orientation,clearance", [("heading", 0.35), ("handheld", 0.35), ("fixed", 0.45)])
def test_every_frame_keeps_clearance_measured_on_the_triangles(two_rooms, orientation, clearance):
    cfg = TrajectoryConfig(orientation=orientation, clearance=clearance, frames=40)
    trajs = plan_trajectories(two_rooms, 3, seed=1, config=cfg)
    for tr in trajs:
        assert len(tr) == 40 or (len(tr) >= cfg.min_frames and tr.meta["warnings"])
        d = brute_clearance(two_rooms, tr.positions)
        assert d.min() >= clearance, (orientation, d.min())
        assert not segments_hit(two_rooms, tr.positions).any()
        assert tr.meta["planner"]["min_clearance_m"] == pytest.approx(d.min(), abs=1e-9)


def test_planned_frames_and_segments_are_clear_in_four_rooms(four_rooms, planned):
    for tr in planned:
        assert brute_clearance(four_rooms, tr.positions).min() >= 0.35
        assert not segments_hit(four_rooms, tr.positions).any()
        assert validate_trajectory(four_rooms, tr.T_wc, 0.35) == []


def test_open_surface_mesh_thin_walls_are_obstacles():
    mesh = open_surface_rooms()
    trajs = plan_trajectories(mesh, 4, seed=2, config=TrajectoryConfig(frames=40))
    crossed = 0
    for tr in trajs:
        p = tr.positions
        assert brute_clearance(mesh, p).min() >= 0.35
        assert not segments_hit(mesh, p).any()
        assert ((p[:, 0] > 0) & (p[:, 0] < 8) & (p[:, 1] > 0) & (p[:, 1] < 4)).all()  # inside the house
        side = np.sign(p[:, 0] - 4.0)
        if (side != side[0]).any():
            crossed += 1
            k = np.nonzero(side != side[0])[0][0]
            assert 1.55 + 0.35 <= p[k, 1] <= 2.45 - 0.35 + 0.1  # through the door gap
    assert crossed >= 1


def test_doors_are_crossed_and_starts_spread(planned):
    crossings = 0
    for tr in planned:
        p = tr.positions[:, :2]
        # Interior walls of box_rooms(2, 2) are at x, y in [4.1, 4.2].
        crossings += any((np.sign(p[:, k] - 4.15) != np.sign(p[0, k] - 4.15)).any() for k in (0, 1))
    assert crossings >= 2
    starts = np.array([tr.positions[0, :2] for tr in planned])
    gaps = np.linalg.norm(starts[:, None] - starts[None], axis=2)[np.triu_indices(len(starts), 1)]
    assert gaps.min() > 0.5
    headings = np.array([yaw_of(tr.T_wc)[0] for tr in planned])
    assert np.ptp(np.cos(headings)) + np.ptp(np.sin(headings)) > 1.0  # not all the same direction


def test_speed_and_yaw_rate_are_bounded_as_configured(two_rooms):
    cfg = TrajectoryConfig(speed=0.8, fps=10, frames=50, max_yaw_rate=math.radians(25))
    for tr in plan_trajectories(two_rooms, 3, seed=4, config=cfg):
        assert np.allclose(np.diff(tr.timestamps), 0.1)
        v = np.linalg.norm(np.diff(tr.positions, axis=0), axis=1) * cfg.fps
        assert v.max() <= cfg.speed * (1 + 1e-9)
        assert v.min() >= 0.85 * cfg.speed  # constant speed along the curve; chords of bends are shorter
        assert turn_angles(tr.positions).max() <= cfg.max_turn
        assert (np.abs(np.diff(yaw_of(tr.T_wc))) * cfg.fps).max() <= cfg.max_yaw_rate + 1e-9
        # Level heading camera: the whole rotation is the yaw.
        R = tr.T_wc[:, :3, :3]
        assert (rotation_angles(R[:-1], R[1:]) * cfg.fps).max() <= cfg.max_yaw_rate + 1e-9
        assert np.allclose(tr.T_wc[:, :3, 1], [0, 0, -1], atol=1e-9)  # camera y = world down


def test_camera_height_range_and_orientation_conventions(two_rooms):
    cfg = TrajectoryConfig(orientation="fixed", height_range=(1.4, 1.5))
    for tr in plan_trajectories(two_rooms, 3, seed=5, config=cfg):
        z = tr.positions[:, 2]
        assert np.ptp(z) < 1e-12 and 1.4 <= z[0] <= 1.5
        R = tr.T_wc[:, :3, :3]
        assert np.allclose(R, R[0])
        psi = yaw_of(tr.T_wc)[0]
        # SPEC section 1: columns (x_c, y_c, z_c) of a level camera with heading psi.
        assert np.allclose(R[0][:, 2], [math.cos(psi), math.sin(psi), 0], atol=1e-12)
        assert np.allclose(R[0][:, 0], [math.sin(psi), -math.cos(psi), 0], atol=1e-12)
    level = poses_from_angles(np.zeros((1, 3)), np.zeros(1))[0, :3, :3]
    assert np.allclose(level, [[0, 0, 1], [-1, 0, 0], [0, -1, 0]])


def test_heading_follows_travel_and_handheld_jitters_smoothly(two_rooms):
    tr = plan_trajectories(two_rooms, 1, seed=6)[0]
    d = np.diff(tr.positions[:, :2], axis=0)
    travel = np.arctan2(d[:, 1], d[:, 0])
    fwd = tr.T_wc[1:, :3, 2]
    err = np.abs(np.angle(np.exp(1j * (np.arctan2(fwd[:, 1], fwd[:, 0]) - travel))))
    assert np.median(err) < math.radians(15)

    cfg = TrajectoryConfig(orientation="handheld")
    hh = plan_trajectories(two_rooms, 1, seed=6, config=cfg)[0]
    up = hh.T_wc[:, :3, 1] @ np.array([0, 0, -1.0])  # cos of tilt of camera y from world down
    tilt = np.arccos(np.clip(up, -1, 1))
    assert 0 < tilt.max() < 4 * cfg.jitter_angle * math.sqrt(2)
    z = hh.positions[:, 2]
    assert 0 < np.ptp(z) < 6 * cfg.jitter_height
    assert np.abs(np.diff(z)).max() < 0.02  # smooth, not white noise


def test_same_seed_same_trajectories(two_rooms):
    a = plan_trajectories(two_rooms, 3, seed=11)
    b = plan_trajectories(two_rooms, 3, seed=11)
    c = plan_trajectories(two_rooms, 3, seed=12)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.T_wc, y.T_wc) and np.array_equal(x.T_wc_noisy, y.T_wc_noisy)
        assert x.meta == y.meta
    assert not all(np.allclose(x.T_wc[0], z.T_wc[0]) for x, z in zip(a, c, strict=True))


def test_small_room_gives_shorter_trajectory_with_warning_or_clear_error():
    small = box_rooms(1, 1, room=1.4, furniture=False)
    trajs = plan_trajectories(small, 1, seed=0, config=TrajectoryConfig(min_frames=2))
    tr = trajs[0]
    assert 2 <= len(tr) < 45 and tr.meta["warnings"]
    assert brute_clearance(small, tr.positions).min() >= 0.35
    with pytest.raises(PanosuncgError, match="could not plan"):
        plan_trajectories(small, 1, seed=0, config=TrajectoryConfig(min_frames=30))
    with pytest.raises(PanosuncgError, match="no free space"):
        plan_trajectories(box_rooms(1, 1, room=0.7, furniture=False), 1, seed=0)


# ---------------------------------------------------------------- files


def test_save_load_roundtrip_and_evo_reads_tum(tmp_path, planned):
    from evo.tools import file_interface

    tr = planned[1]
    d = save_trajectory(tr, tmp_path / "traj_01", imu=True)
    assert sorted(p.name for p in d.iterdir()) == ["imu.csv", "poses.txt", "poses_noisy.txt", "trajectory.json"]
    back = load_trajectory(d)
    assert np.allclose(back.T_wc, tr.T_wc, atol=1e-8) and np.allclose(back.T_wc_noisy, tr.T_wc_noisy, atol=1e-8)
    assert np.allclose(back.timestamps, np.arange(len(tr)) / 5.0)
    meta = json.loads((d / "trajectory.json").read_text())
    assert meta["fps"] == 5.0 and meta["speed"] == 0.5 and meta["seed"] == 7
    assert meta["noise_model"]["noise_scale"] == 1.0 and meta["config"]["clearance"] == 0.35
    for name, T in (("poses.txt", tr.T_wc), ("poses_noisy.txt", tr.T_wc_noisy)):
        ev = file_interface.read_tum_trajectory_file(d / name)
        assert np.allclose(ev.positions_xyz, T[:, :3, 3], atol=1e-8)
        assert np.allclose(ev.poses_se3, T, atol=1e-7)
        assert np.allclose(ev.timestamps, tr.timestamps)


# ---------------------------------------------------------------- noisy poses


def straight_fixed(n=46, fps=5.0, speed=0.5):
    t = np.arange(n) / fps
    pos = np.column_stack([speed * t, np.zeros(n), np.full(n, 1.5)])
    return t, poses_from_angles(pos, np.zeros(n))


@pytest.mark.parametrize("scale", [1.0, 10.0])
def test_noisy_relative_motions_are_the_per_interval_bias_model(planned, scale):
    """SPEC section 7: each consecutive motion is corrupted by one interval's biases only."""
    tr = planned[0]
    t, seed = tr.timestamps, tr.meta["noise_model"]["seed"]
    Tn = noisy_poses(tr.T_wc, t, seed, noise_scale=scale)
    bg, ba = bias_vectors(seed, scale)
    assert np.allclose(np.abs(bg), GYRO_BIAS * scale) and np.allclose(np.abs(ba), ACCEL_BIAS * scale)
    assert np.allclose(Tn[0], tr.T_wc[0], atol=1e-12)  # the chain starts at the true first pose
    dt = np.diff(t)
    true_rel = np.linalg.inv(tr.T_wc[:-1]) @ tr.T_wc[1:]
    noisy_rel = np.linalg.inv(Tn[:-1]) @ Tn[1:]  # what Noisy PoseGT training reads from poses_noisy.txt
    # rotation: Exp(b_g dt) in frame i; translation: + b_a dt^2 / 2 in frame i, for every interval
    err = Rotation.from_matrix(noisy_rel[:, :3, :3] @ np.swapaxes(true_rel[:, :3, :3], 1, 2)).as_rotvec()
    assert np.allclose(err, bg * dt[:, None], atol=1e-9)
    assert np.allclose(noisy_rel[:, :3, 3] - true_rel[:, :3, 3], 0.5 * ba * dt[:, None] ** 2, atol=1e-9)
    if scale == 1.0:  # at 5 fps: about 0.16 deg and 6 mm per interval, whatever the trajectory's length
        assert np.degrees(np.linalg.norm(err, axis=1)) == pytest.approx(0.16, abs=0.005)
        assert np.linalg.norm(0.5 * ba * dt[0] ** 2) == pytest.approx(0.0064, abs=0.0003)
    # ... while the chained poses drift along the trajectory, as a tracker's do
    assert rotation_angles(tr.T_wc[-1:, :3, :3], Tn[-1:, :3, :3])[0] > 0.5 * np.linalg.norm(bg) * dt[0]


def test_noisy_poses_without_noise_and_without_rotation():
    t, T = straight_fixed()
    assert np.allclose(noisy_poses(T, t, 0, noise_scale=0.0), T, rtol=0, atol=1e-12)
    Tn = noisy_poses(T, t, seed=3)
    bg, _ = bias_vectors(3, 1.0)
    # a camera that does not turn: the orientation error grows as Exp(b_g t), as the gyroscope integrates
    assert np.allclose(rotation_angles(T[:, :3, :3], Tn[:, :3, :3]), np.linalg.norm(bg) * t, rtol=1e-9, atol=1e-12)


def test_imu_readings_carry_the_biases_and_integrate_to_the_noisy_orientation(planned):
    tr = planned[2]
    seed = tr.meta["noise_model"]["seed"]
    imu = simulate_imu(tr.T_wc, tr.timestamps, seed)
    R = Rotation.from_matrix(tr.T_wc[0, :3, :3])
    dt = np.diff(tr.timestamps)
    for i in range(len(tr) - 1):
        R = R * Rotation.from_rotvec(imu[i, 1:4] * dt[i])
        assert np.allclose(R.as_matrix(), tr.T_wc_noisy[i + 1, :3, :3], atol=1e-9)
    # A level camera at rest reads gravity on its y axis (down) plus the bias.
    t, T = straight_fixed(n=5, speed=0.0)
    rest = simulate_imu(T, t, seed)
    bg, ba = bias_vectors(seed, 1.0)
    assert np.allclose(rest[:, 4:7], np.array([0, -9.80665, 0]) + ba)
    assert np.allclose(rest[:, 1:4], bg)


# ---------------------------------------------------------------- validation and waypoints


def test_validate_reports_each_violating_frame_with_its_clearance(two_rooms):
    n = 41
    x = np.linspace(2.0, 6.0, n)  # straight through the wall at x = 4.1 .. 4.2, away from the door
    T = poses_from_angles(np.column_stack([x, np.full(n, 0.8), np.full(n, 1.5)]), np.zeros(n))
    v = validate_trajectory(two_rooms, T, 0.35)
    d = brute_clearance(two_rooms, T[:, :3, 3])
    frames = {e.frame for e in v if e.reason == "clearance"}
    assert frames == set(np.nonzero(d < 0.35)[0].tolist())
    assert all(abs(e.clearance_m - d[e.frame]) < 1e-9 for e in v)
    # Outside the house: clear of all geometry, but no floor below.
    out = poses_from_angles(np.array([[-2.0, 1.0, 1.5], [-2.1, 1.0, 1.5]]), np.zeros(2))
    assert [e.reason for e in validate_trajectory(two_rooms, out, 0.35)] == ["no floor", "no floor"]


def test_crossing_a_thin_plane_between_frames_is_reported():
    mesh = open_surface_rooms()
    T = poses_from_angles(np.array([[3.5, 0.8, 1.5], [4.5, 0.8, 1.5]]), np.zeros(2))
    v = validate_trajectory(mesh, T, 0.0)
    assert [(e.frame, e.reason) for e in v] == [(1, "crossing")]


def test_waypoints_through_a_wall_are_reported_not_accepted(two_rooms):
    path = EXAMPLES / "two_rooms_through_wall.csv"
    with pytest.raises(PanosuncgError, match=r"frames violate.*frame \d+"):
        from_waypoints(path, two_rooms)
    tr = from_waypoints(path, two_rooms, strict=False)
    bad = brute_clearance(two_rooms, tr.positions) < 0.35
    assert bad.any() and {v["frame"] for v in tr.meta["violations"]} >= set(np.nonzero(bad)[0].tolist())


def test_example_waypoints_are_smooth_clear_and_follow_speed_and_look_at(two_rooms):
    walk = from_waypoints(EXAMPLES / "two_rooms_walk.json", two_rooms)
    p = walk.positions
    assert brute_clearance(two_rooms, p).min() >= 0.35 and not segments_hit(two_rooms, p).any()
    assert p[0, 0] < 4.1 < p[-1, 0]  # through the door
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) * 5.0
    assert v.max() <= 0.5 + 0.02 and v.min() < 0.35  # slows down for the door
    assert np.abs(np.diff(p[:, 2])).max() < 0.05 and p[-1, 2] > p[0, 2]  # rises from 1.5 to 1.6 m

    look = from_waypoints(EXAMPLES / "two_rooms_look_at.csv", two_rooms)
    to_target = np.array([1.7, 2.9, 0.75]) - look.positions
    to_target /= np.linalg.norm(to_target, axis=1, keepdims=True)
    assert np.allclose(np.einsum("ni,ni->n", look.T_wc[:, :3, 2], to_target), 1.0, atol=1e-9)
    assert brute_clearance(two_rooms, look.positions).min() >= 0.35


@pytest.mark.parametrize("text,match", [
    ('{"waypoints": [{"position": [1, 1]}]}', "at least 2"),
    ('{"waypoints": [{"position": [1, 1], "colour": 1}, {"position": [2, 1]}]}', "unknown keys"),
    ('{"waypoints": [{"position": [1, 1], "yaw_deg": 0}, {"position": [2, 1], "look_at": [0, 0, 1]}]}', "either"),
    ('{"waypoints": [{"position": [1, "a"]}, {"position": [2, 1]}]}', "not a number"),
    ("{", "invalid JSON"),
])
def test_malformed_waypoints_are_clear_errors(tmp_path, two_rooms, text, match):
    p = tmp_path / "w.json"
    p.write_text(text)
    with pytest.raises(PanosuncgError, match=match):
        from_waypoints(p, two_rooms)


# ---------------------------------------------------------------- scenes from files, plot, CLI


def test_gltf_mesh_file_is_converted_to_z_up(tmp_path, two_rooms):
    to_gltf = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], dtype=float)  # world -> glTF
    two_rooms.copy().apply_transform(to_gltf).export(tmp_path / "scene.glb")
    tr = plan_trajectories(tmp_path / "scene.glb", 1, seed=0)[0]
    assert 1.35 <= tr.positions[0, 2] <= 1.6
    assert brute_clearance(two_rooms, tr.positions).min() >= 0.35


def test_plot_writes_png(tmp_path, four_rooms, planned):
    from panosuncg.fileio import read_png

    plot_trajectories(four_rooms, planned, tmp_path / "top.png")
    img = read_png(tmp_path / "top.png")
    assert img.ndim == 3 and img.shape[0] > 200 and len(np.unique(img.reshape(-1, img.shape[2]), axis=0)) > 10


def run_cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out + out.err


def test_cli_plan_and_validate(tmp_path, two_rooms, capsys):
    mesh_file = tmp_path / "rooms.ply"
    two_rooms.export(mesh_file)
    out = tmp_path / "out"
    code, text = run_cli(["trajectory", "plan", str(mesh_file), "--count", "2", "--seed", "3", "--frames", "30",
                          "--out", str(out), "--imu"], capsys)
    assert code == 0, text
    assert (out / "trajectories.png").is_file() and (out / "traj_01" / "imu.csv").is_file()
    assert len(read_tum(out / "traj_00" / "poses.txt")[0]) == 30
    code, text = run_cli(["trajectory", "validate", str(mesh_file), str(out / "traj_00")], capsys)
    assert code == 0 and "ok" in text

    # A user's TUM file through the wall: each bad frame reported, non-zero exit.
    from panosuncg.geometry.poses import write_tum

    n = 21
    x = np.linspace(3.0, 5.0, n)
    T = poses_from_angles(np.column_stack([x, np.full(n, 0.8), np.full(n, 1.5)]), np.zeros(n))
    write_tum(tmp_path / "user.txt", np.arange(n) / 5.0, T)
    code, text = run_cli(["trajectory", "validate", str(mesh_file), str(tmp_path / "user.txt")], capsys)
    bad = np.nonzero(brute_clearance(two_rooms, T[:, :3, 3]) < 0.35)[0]
    assert code == 1 and "violate" in text
    for i in bad:
        assert f"frame {i}:" in text

    code, text = run_cli(["trajectory", "plan", str(mesh_file), "--out", str(tmp_path / "w"),
                          "--waypoints", str(EXAMPLES / "two_rooms_through_wall.csv")], capsys)
    assert code == 1 and "frame" in text and not (tmp_path / "w" / "traj_00").exists()


def test_config_rejects_unknown_and_unsafe_fields():
    with pytest.raises(ValueError):
        TrajectoryConfig(speeed=1.0)
    with pytest.raises(ValueError, match="obstacle_low"):
        TrajectoryConfig(height_range=(0.3, 1.0))
    assert TrajectoryConfig().step == pytest.approx(0.1)



def test_generated_apartment_trajectories_are_clear_and_cross_doors(tmp_path):
    from panosuncg.scenes import generate_scene, load_preset, save_scene

    scene = generate_scene(0, load_preset("apartment"))
    save_scene(scene, tmp_path / "scene_00000")
    trajs = plan_trajectories(tmp_path / "scene_00000", 3, seed=0, config=TrajectoryConfig(frames=30))
    mesh = scene.mesh()
    for tr in trajs:
        assert len(tr) == 30 and tr.meta["scene"] == "scene_00000"
        assert brute_clearance(mesh, tr.positions).min() >= 0.35
        assert not segments_hit(mesh, tr.positions).any()
    assert sum(tr.meta["planner"]["crosses_door"] for tr in trajs) >= 1


def test_short_frame_target_lowers_the_default_min_frames():
    from panosuncg.trajectories import TrajectoryConfig

    assert TrajectoryConfig(frames=6).min_frames == 6
    assert TrajectoryConfig(frames=45).min_frames == 10
    with pytest.raises(ValueError, match="min_frames"):
        TrajectoryConfig(frames=6, min_frames=8)


def test_trajectory_tools_and_tum_files_do_not_import_torch():
    """The planner, the CLI and TUM I/O are numpy-only: torch's ~2 s import is not paid there."""
    import subprocess
    import sys

    code = ("import sys; import panosuncg.cli, panosuncg.cli.trajectory, panosuncg.trajectories; "
            "from panosuncg.geometry import read_tum, write_tum, make_pose; "
            "assert 'torch' not in sys.modules, 'torch was imported'; "
            "from panosuncg.geometry import CubePad; assert 'torch' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
