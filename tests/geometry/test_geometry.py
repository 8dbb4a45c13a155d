"""Geometry core: SPEC sections 1-4 conventions, Phi, Psi/xi, cube padding, poses, TUM."""

import math

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from panosuncg import geometry as G


def smooth_field(d: torch.Tensor) -> torch.Tensor:
    """A smooth function of direction [..., 3] -> [..., 3]."""
    x, y, z = d.unbind(-1)
    return torch.stack([0.5 + 0.4 * x, 0.5 + 0.3 * y * z + 0.2 * z, 0.5 + 0.25 * torch.sin(2 * x + y)], -1)


def box_range(d: torch.Tensor, lo=(-2.0, -1.2, -2.5), hi=(3.0, 1.4, 4.0)) -> torch.Tensor:
    """Range from the origin to the inside of an axis-aligned box along unit rays [..., 3]."""
    lo, hi = torch.tensor(lo, dtype=d.dtype), torch.tensor(hi, dtype=d.dtype)
    with torch.no_grad():
        t = torch.where(d > 0, hi / d.clamp_min(1e-12), lo / d.clamp_max(-1e-12))
        t = torch.where(d.abs() < 1e-12, torch.full_like(t, 1e9), t)
    return t.min(-1).values


def test_spec_pixel_angles_and_rays():
    lon, lat = G.pixel_grid_angles(4)
    assert torch.allclose(lon[0], torch.tensor([-0.875, -0.625, -0.375, -0.125, 0.125, 0.375, 0.625, 0.875]) * math.pi)
    assert torch.allclose(lat[:, 0], torch.tensor([-0.375, -0.125, 0.125, 0.375]) * math.pi)
    rays = G.equirect_rays(64)
    # image centre looks forward, top looks up (-y), u grows turning right (+x)
    assert torch.allclose(rays[32, 64], torch.tensor([0.0, 0.0, 1.0]), atol=0.05)
    assert rays[0, 64, 1] < -0.99
    assert rays[32, 80, 0] > 0.3 and rays[32, 48, 0] < -0.3
    assert rays[32, 0, 2] < -0.99 and rays[32, -1, 2] < -0.99
    u, v = G.rays_to_pixels(rays, 64)
    uu, vv = torch.meshgrid(torch.arange(64.0), torch.arange(128.0), indexing="ij")
    assert torch.allclose(u, vv, atol=1e-3) and torch.allclose(v, uu, atol=1e-3)


def test_face_table_matches_spec():
    R = G.face_rotations()
    expect = {  # forward, face-right, face-down
        "back": ([0, 0, -1], [-1, 0, 0], [0, 1, 0]),
        "down": ([0, 1, 0], [1, 0, 0], [0, 0, -1]),
        "front": ([0, 0, 1], [1, 0, 0], [0, 1, 0]),
        "left": ([-1, 0, 0], [0, 0, 1], [0, 1, 0]),
        "right": ([1, 0, 0], [0, 0, -1], [0, 1, 0]),
        "up": ([0, -1, 0], [1, 0, 0], [0, 0, 1]),
    }
    for f, name in enumerate(G.FACES):
        fwd, right, down = (torch.tensor(v, dtype=torch.float32) for v in expect[name])
        assert torch.allclose(R[f][:, 2], fwd) and torch.allclose(R[f][:, 0], right) and torch.allclose(R[f][:, 1], down)


def test_face_adjacency_front_edges():
    w = 8
    rays = G.face_rays(w)
    fi = {n: i for i, n in enumerate(G.FACES)}
    # front's top edge meets up's bottom edge; front-right meets right-left; front-bottom meets down-top
    assert torch.allclose(rays[fi["front"], 0, :], rays[fi["up"], -1, :], atol=0.2)
    assert torch.allclose(rays[fi["front"], :, -1], rays[fi["right"], :, 0], atol=0.2)
    assert torch.allclose(rays[fi["front"], -1, :], rays[fi["down"], 0, :], atol=0.2)


def test_equi_cube_round_trip_smooth_image():
    h = 128
    img = smooth_field(G.equirect_rays(h)).permute(2, 0, 1)[None]
    cube = G.equi_to_cube(img)
    expect_cube = smooth_field(G.face_rays(h // 2)).permute(0, 3, 1, 2)[None]
    assert (cube - expect_cube).abs().max() < 0.01
    back = G.cube_to_equi(cube, h)
    # bound: two bilinear resamplings; the worst pixels are at the poles, where the
    # equirect grid stops half a row short of lat = +-pi/2
    assert (back - img).abs().max() < 0.02
    assert (back - img).abs().mean() < 0.002


def test_equi_cube_round_trip_depth_nearest():
    h = 128
    depth = box_range(G.equirect_rays(h, dtype=torch.float64)).float()[None, None]
    cube = G.equi_to_cube(depth, mode="nearest")
    exact_cube = box_range(G.face_rays(h // 2, dtype=torch.float64)).float()
    rel = ((cube[0, :, 0] - exact_cube) / exact_cube).abs()
    assert torch.quantile(rel.flatten(), 0.5) < 0.01 and torch.quantile(rel.flatten(), 0.99) < 0.05
    back = G.cube_to_equi(cube, h, mode="nearest")
    rel = ((back - depth) / depth).abs()
    assert torch.quantile(rel.flatten(), 0.5) < 0.01 and torch.quantile(rel.flatten(), 0.99) < 0.06
    # nearest never invents values: every output is one of the input values
    assert torch.isin(back.flatten(), depth.flatten()).all()


@pytest.mark.parametrize("pad", [1, 2, 3])
def test_cube_padding_unfolds_across_edges(pad):
    w = 6
    h = w / 2
    R = G.face_rotations(dtype=torch.float64)
    dirs = G.face_rays(w, dtype=torch.float64)  # [6, w, w, 3] value = own direction
    padded = G.cube_pad(dirs.permute(0, 3, 1, 2).contiguous(), pad).permute(0, 2, 3, 1)
    n = w + 2 * pad
    assert padded.shape == (6, n, n, 3)
    assert torch.equal(padded[:, pad:-pad, pad:-pad], dirs)  # interior untouched
    for f in range(6):
        right, down, fwd = R[f][:, 0], R[f][:, 1], R[f][:, 2]
        for i in range(n):
            for j in range(n):
                x, y = j - pad + 0.5 - h, i - pad + 0.5 - h
                ex, ey = abs(x) - h, abs(y) - h
                if ex <= 0 and ey <= 0:
                    continue
                src = padded[f, i, j]
                # the source pixel's point on the cube surface (half-size h)
                s = src / src.abs().max() * h
                src_face = int(torch.argmax(R.transpose(1, 2)[:, 2] @ src))
                assert src_face != f
                if ex > 0 and ey > 0:  # corner: from one of the two neighbours across its edges
                    nbrs = {int(torch.argmax(R[:, :, 2] @ (right * math.copysign(1, x)))), int(torch.argmax(R[:, :, 2] @ (down * math.copysign(1, y))))}
                    assert src_face in nbrs
                    continue
                # edge: same coordinate along the shared edge, (k - 0.5) px into the neighbour
                if ex > 0:
                    axis, across, along, k = right * math.copysign(1, x), down, y, ex
                else:
                    axis, across, along, k = down * math.copysign(1, y), right, x, ey
                nbr_fwd = R[src_face][:, 2]
                assert torch.allclose(nbr_fwd, axis, atol=1e-9)  # neighbour lies across that edge
                assert abs(float(s @ across) - along) < 1e-6
                assert abs((h - float(s @ fwd)) - k) < 1e-6


def test_cube_padding_keeps_smooth_field_continuous():
    w = 16
    field = smooth_field(G.face_rays(w)).permute(0, 3, 1, 2).contiguous()
    padded = G.CubePad(2)(field)
    # compare with the field at the padded pixels' true (unfolded-point) directions: gradient ~ 1/w
    diffs = (padded[:, :, 2:-2, 1] - padded[:, :, 2:-2, 2]).abs()
    assert diffs.max() < 0.1


def test_psi_then_xi_returns_pixels():
    h = 32
    depth = torch.rand(2, 1, h, 2 * h) * 5 + 0.5
    pts = G.depth_to_points_equi(depth)
    assert torch.allclose(pts.norm(dim=-1), depth[:, 0], atol=1e-5)
    u, v = G.rays_to_pixels(pts, h)
    vv, uu = torch.meshgrid(torch.arange(float(h)), torch.arange(2.0 * h), indexing="ij")
    assert torch.allclose(u, uu.expand_as(u), atol=2e-3) and torch.allclose(v, vv.expand_as(v), atol=2e-3)
    w = 8
    dc = torch.rand(1, 6, 1, w, w) + 1
    pc = G.depth_to_points_cube(dc)
    face, fx, fy = G.rays_to_cube(pc)
    assert torch.equal(face[0], torch.arange(6)[:, None, None].expand(6, w, w))
    cols = (fx + 1) * w / 2 - 0.5
    assert torch.allclose(cols[0], torch.arange(float(w)).expand(6, w, w), atol=1e-4)


def test_identity_warp_and_longitude_shift():
    h = 16
    img = torch.rand(1, 3, h, 2 * h)
    depth = torch.rand(1, 1, h, 2 * h) * 4 + 1
    eye = torch.eye(4)[None]
    assert torch.allclose(G.warp_equi(img, depth, eye), img, atol=1e-4)
    k = 5
    alpha = 2 * math.pi * k / (2 * h)
    T = torch.eye(4)[None]
    T[0, :3, :3] = torch.tensor(Rotation.from_euler("y", alpha).as_matrix(), dtype=torch.float32)
    warped = G.warp_equi(img, depth, T)
    assert torch.allclose(warped, torch.roll(img, -k, dims=-1), atol=1e-4)
    cube = G.equi_to_cube(img)
    dcube = G.equi_to_cube(depth, mode="nearest")
    assert torch.allclose(G.warp_cube(cube, dcube, eye), cube, atol=1e-4)


def test_translation_warp_matches_independent_reprojection():
    h = 32
    rays = G.equirect_rays(h, dtype=torch.float64)
    depth = box_range(rays)[None, None]
    t = torch.tensor([0.3, 0.0, -0.2], dtype=torch.float64)
    # source camera displaced by t: source image of a field painted on the box walls
    def paint(p):
        return torch.stack([torch.sin(3 * p[..., 0]) + torch.cos(2 * p[..., 2]), torch.cos(3 * p[..., 1]), p[..., 2] * 0.1], -1)

    src_depth = box_range(rays, lo=(-2.3, -1.2, -2.3), hi=(2.7, 1.4, 4.2))  # same box seen from t
    src = paint(rays * src_depth[..., None] + t).permute(2, 0, 1)[None]
    T_src_tgt = torch.eye(4, dtype=torch.float64)[None]
    T_src_tgt[0, :3, 3] = -t
    warped = G.warp_equi(src, depth, T_src_tgt)
    expect = paint(rays * depth[0, 0, ..., None]).permute(2, 0, 1)[None]
    err = (warped - expect).abs().mean()
    assert err < 0.05
    wrong = G.warp_equi(src, depth, torch.eye(4, dtype=torch.float64)[None])
    assert (wrong - expect).abs().mean() > 3 * err


def test_rotations_match_scipy():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(50, 3))
    aa = v / np.linalg.norm(v, axis=1, keepdims=True) * rng.uniform(0, 3.1, size=(50, 1))
    R = G.axis_angle_to_matrix(torch.tensor(aa))
    assert np.allclose(R.numpy(), Rotation.from_rotvec(aa).as_matrix(), atol=1e-9)
    assert np.allclose(G.matrix_to_axis_angle(R).numpy(), aa, atol=1e-7)
    q = G.matrix_to_quaternion(R).numpy()
    qs = Rotation.from_rotvec(aa).as_quat()
    qs = np.where(qs[:, 3:] < 0, -qs, qs)
    assert np.allclose(q, qs, atol=1e-9)
    assert np.allclose(G.rotation_angle(R).numpy(), np.linalg.norm(aa, axis=1), atol=1e-7)
    # near-zero and near-pi angles
    tiny = torch.tensor([[1e-9, 0, 0], [0, math.pi - 1e-6, 0]], dtype=torch.float64)
    assert torch.allclose(G.matrix_to_axis_angle(G.axis_angle_to_matrix(tiny)).abs(), tiny.abs(), atol=1e-5)
    g = torch.zeros(3, dtype=torch.float64, requires_grad=True)
    G.axis_angle_to_matrix(g).sum().backward()
    assert torch.isfinite(g.grad).all()


def test_relative_pose_and_inverse():
    rng = np.random.default_rng(1)
    Ta = G.make_pose(Rotation.random(random_state=2).as_matrix(), rng.normal(size=3))
    Tb = G.make_pose(Rotation.random(random_state=3).as_matrix(), rng.normal(size=3))
    Tab = G.relative_pose_np(Ta, Tb)
    assert np.allclose(Ta @ Tab, Tb)
    assert np.allclose(G.invert_pose_np(Ta) @ Ta, np.eye(4))
    assert np.allclose(G.relative_pose(torch.tensor(Ta), torch.tensor(Tb)).numpy(), Tab)
    v = torch.tensor([0.1, -0.2, 0.3, 0.05, 0.2, -0.1], dtype=torch.float64)
    assert torch.allclose(G.matrix_to_pose_vec(G.pose_vec_to_matrix(v)), v)


def test_level_camera_convention():
    R = G.level_camera_rotation(0.0)
    assert np.allclose(R, np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=float))
    R90 = G.level_camera_rotation(math.pi / 2)
    assert np.allclose(R90[:, 2], [0, 1, 0]) and np.isclose(np.linalg.det(R90), 1)


def test_tum_round_trip_and_evo(tmp_path):
    rng = np.random.default_rng(4)
    n = 12
    T = G.make_pose(Rotation.random(n, random_state=5).as_matrix(), rng.normal(size=(n, 3)))
    ts = np.arange(n) / 5.0
    p = tmp_path / "poses.txt"
    G.write_tum(p, ts, T, header="test trajectory")
    ts2, T2 = G.read_tum(p)
    assert np.allclose(ts, ts2) and np.allclose(T, T2, atol=1e-8)
    from evo.tools import file_interface

    traj = file_interface.read_tum_trajectory_file(str(p))
    assert np.allclose(traj.poses_se3, T, atol=1e-8)
    assert np.allclose(traj.timestamps, ts)


@pytest.mark.parametrize(
    "text,msg",
    [("0 1 2 3 0 0 0\n", "expected 8"), ("0 1 2 x 0 0 0 1\n", "not a number"), ("0 1 2 3 0 0 0 2\n", "norm"), ("# only\n", "no poses"), ("0 nan 0 0 0 0 0 1\n", "non-finite")],
)
def test_tum_rejects_malformed(tmp_path, text, msg):
    from panosuncg.errors import PanosuncgError

    p = tmp_path / "bad.txt"
    p.write_text(text)
    with pytest.raises(PanosuncgError, match=msg):
        G.read_tum(p)


def test_gradients_flow_through_warp():
    h = 8
    src = torch.rand(1, 3, h, 2 * h, requires_grad=True)
    depth = (torch.rand(1, 1, h, 2 * h) + 1).requires_grad_()
    pose = torch.zeros(1, 6, requires_grad=True)
    out = G.warp_equi(src, depth, G.pose_vec_to_matrix(pose + torch.tensor([0.1, 0, 0, 0, 0.05, 0])))
    out.sum().backward()
    assert src.grad.abs().sum() > 0 and depth.grad.abs().sum() > 0 and pose.grad.abs().sum() > 0


def test_rays_to_angles_has_finite_gradients_at_the_poles():
    from panosuncg.geometry.equirect import rays_to_angles

    d = torch.tensor([[1e-4, 1.0, 0.0], [0.0, -2.0, 1e-5], [3e-4, 1.0, -2e-4], [0.3, 0.2, 0.9]], requires_grad=True)
    lon, lat = rays_to_angles(d)
    (lon.sum() + lat.sum()).backward()
    assert torch.isfinite(d.grad).all()
    ref = torch.asin(d[:, 1] / d.norm(dim=-1))
    assert torch.allclose(lat, ref, atol=1e-3)
    assert float(lat[3].detach()) == pytest.approx(math.asin(0.2 / math.sqrt(0.94)), abs=1e-6)
