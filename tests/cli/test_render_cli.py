"""``panosuncg render`` on a real generated scene and planned trajectory, checked against an
Embree ray cast of ``Scene.mesh()`` (so the Mitsuba export and the labels agree too)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from panosuncg.cli import main
from panosuncg.fileio import read_depth_exr, read_png
from panosuncg.geometry.equirect import equirect_rays
from panosuncg.geometry.poses import read_tum
from panosuncg.scenes import generate_scene, load_preset, save_scene
from panosuncg.trajectories import TrajectoryConfig, plan_trajectories, save_trajectory


@pytest.fixture(scope="module")
def scene_and_traj(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli")
    scene = generate_scene(11, load_preset("tiny"))
    save_scene(scene, tmp / "scene")
    traj = plan_trajectories(scene, 1, 11, TrajectoryConfig(frames=3, min_frames=2))[0]
    save_trajectory(traj, tmp / "traj")
    return scene, tmp


def run_cli(args: list[str]) -> int:
    with pytest.raises(SystemExit) as exc:
        main(args)
    return exc.value.code


def test_render_cli_matches_mesh_ray_cast(scene_and_traj):
    scene, tmp = scene_and_traj
    out = tmp / "frames"
    assert run_cli(["render", str(tmp / "scene"), str(tmp / "traj"), "--out", str(out), "--height", "32", "--spp", "4"]) == 0
    _, poses = read_tum(tmp / "traj/poses.txt")
    mesh = scene.mesh(include_emitters=True)
    caster = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    dirs = equirect_rays(32, dtype=torch.float64).numpy().reshape(-1, 3)
    for i, T in enumerate(poses):
        assert read_png(out / f"rgb/{i:06d}.png").shape == (32, 64, 3)
        depth = read_depth_exr(out / f"depth/{i:06d}.exr").reshape(-1)
        d = dirs @ T[:3, :3].T
        o = np.broadcast_to(T[:3, 3], d.shape)
        tri, ray, loc = caster.intersects_id(o, d, multiple_hits=False, return_locations=True)
        ref = np.zeros(len(d))
        ref[ray] = np.linalg.norm(loc - o[ray], axis=1)
        assert np.mean(np.abs(depth - ref) < 1e-3) >= 0.999
        sem = read_png(out / f"semantic/{i:06d}.png").reshape(-1)
        assert np.mean(sem[ray] == mesh.face_attributes["semantic"][tri]) >= 0.99


def test_render_cli_cubemap_and_errors(scene_and_traj, capsys):
    _, tmp = scene_and_traj
    out = tmp / "cube"
    args = ["render", str(tmp / "scene"), str(tmp / "traj"), "--out", str(out), "--height", "32", "--spp", "2",
            "--cubemap", "--modalities", "depth,semantic"]
    assert run_cli(args) == 0
    assert read_depth_exr(out / "depth/000000.exr").shape == (16, 96)  # six 16 x 16 faces
    assert not (out / "rgb").exists()
    capsys.readouterr()
    assert run_cli(["render", str(tmp / "scene"), str(tmp / "traj"), "--out", str(out), "--modalities", "albedo"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "albedo" in err[0]
