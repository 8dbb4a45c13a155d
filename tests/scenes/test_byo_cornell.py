"""Done-when of issue 23: the original Cornell Box imports with no flags, plans with a relaxed,
stated setting, renders (``--frames`` subset, poses written), and its depth matches an
independent Embree ray cast of the imported mesh; point clouds of strided and cubemap
frames lie on that mesh."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from panosuncg.cli import main
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_depth_exr, read_json, read_png, write_depth_exr
from panosuncg.geometry.cubemap import face_rays
from panosuncg.geometry.equirect import equirect_rays
from panosuncg.geometry.poses import read_tum
from panosuncg.render.renderer import faces_to_strip

CORNELL = Path(__file__).parents[1] / "assets" / "cornell" / "CornellBox-Original.obj"
# The relaxed setting: the box is 2 m wide and holds two boxes, so slow steps and 0.15 m clearance.
RELAXED = ["--speed", "0.08", "--clearance", "0.15", "--frames", "6"]


def run_cli(args: list[str]) -> int:
    with pytest.raises(SystemExit) as exc:
        main(args)
    return exc.value.code


@pytest.fixture(scope="module")
def cornell(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cornell")
    shutil.copytree(CORNELL.parent, tmp / "download")
    assert run_cli(["scene", "import", str(tmp / "download" / CORNELL.name), "--out", str(tmp / "scene")]) == 0
    shutil.rmtree(tmp / "download")  # the folder must not need its source
    assert run_cli(["trajectory", "plan", str(tmp / "scene"), "--count", "1", "--out", str(tmp / "trajs"),
                    "--no-plot", *RELAXED]) == 0
    root = tmp / "data"  # the dataset layout the point-cloud export reads: ROOT/<scene>/<traj>/
    common = ["--height", "32", "--spp", "2", "--no-denoise", "--modalities", "rgb,depth,semantic"]
    assert run_cli(["render", str(tmp / "scene"), str(tmp / "trajs" / "traj_00"), "--out",
                    str(root / "cb" / "equi"), "--frames", "0,3-5:2", *common]) == 0
    assert run_cli(["render", str(tmp / "scene"), str(tmp / "trajs" / "traj_00"), "--out",
                    str(root / "cb" / "cube"), "--frames", "2", "--cubemap", *common]) == 0
    from panosuncg.scenes import load_scene

    return tmp, root, load_scene(tmp / "scene").mesh(include_emitters=True)


def _ray_cast(mesh, T: np.ndarray, rays: np.ndarray) -> np.ndarray:
    caster = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    d = rays.reshape(-1, 3) @ T[:3, :3].T
    o = np.broadcast_to(T[:3, 3], d.shape)
    _, ray, loc = caster.intersects_id(o, d, multiple_hits=False, return_locations=True)
    ref = np.zeros(len(d))
    ref[ray] = np.linalg.norm(loc - o[ray], axis=1)
    return ref.reshape(rays.shape[:-1])


def test_cornell_renders_the_frames_asked_for_and_writes_their_poses(cornell):
    tmp, root, _ = cornell
    out = root / "cb" / "equi"
    assert sorted(p.name for p in (out / "depth").iterdir()) == ["000000.exr", "000003.exr", "000005.exr"]
    stamps, poses = read_tum(out / "poses.txt")
    all_stamps, all_poses = read_tum(tmp / "trajs" / "traj_00" / "poses.txt")
    assert np.allclose(stamps, all_stamps[[0, 3, 5]]) and np.allclose(poses, all_poses[[0, 3, 5]], atol=1e-8)
    meta = read_json(out / "render.json")
    assert meta["frames"] == [0, 3, 5] and set(meta["files"]) >= {"poses.txt", "depth/000003.exr"}


def test_cornell_depth_matches_an_independent_ray_cast(cornell):
    tmp, root, mesh = cornell
    _, poses = read_tum(tmp / "trajs" / "traj_00" / "poses.txt")
    for i in (0, 3, 5):
        depth = read_depth_exr(root / "cb" / "equi" / f"depth/{i:06d}.exr")
        ref = _ray_cast(mesh, poses[i], equirect_rays(32, dtype=torch.float64).numpy())
        assert (ref > 0).mean() > 0.7  # the open side lets some rays out
        assert np.mean(np.abs(depth - ref) < 1e-3) >= 0.995
    cube = read_depth_exr(root / "cb" / "cube" / "depth/000002.exr")
    ref = _ray_cast(mesh, poses[2], faces_to_strip(face_rays(16, dtype=torch.float64).numpy()))
    assert cube.shape == (16, 96) and np.mean(np.abs(cube - ref) < 1e-3) >= 0.995


@pytest.mark.parametrize(("traj", "frame", "stride"), [("equi", 3, 1), ("equi", 3, 3), ("equi", 5, 2), ("cube", 2, 1),
                                                       ("cube", 2, 3)])
def test_point_clouds_lie_on_the_mesh_with_their_colours(cornell, tmp_path, traj, frame, stride):
    from panosuncg.fileio import write_png
    from panosuncg.preview import frame_points

    _, root, mesh = cornell
    shutil.copytree(root / "cb" / traj, tmp_path / "cb" / traj)
    # colour = semantic class (noise-free), so each point's colour must name the face it lies on
    sem = read_png(tmp_path / "cb" / traj / f"semantic/{frame:06d}.png").astype(np.uint8)
    write_png(tmp_path / "cb" / traj / f"rgb/{frame:06d}.png", np.repeat(sem[..., None], 3, axis=2))
    pts, cols = frame_points(tmp_path, "cb", traj, frame, stride=stride)
    full = read_depth_exr(root / "cb" / traj / f"depth/{frame:06d}.exr")
    assert len(pts) == int((full[::stride, ::stride] > 0).sum())
    _, dist, tri = trimesh.proximity.closest_point(mesh, pts)
    assert np.quantile(dist, 0.99) < 2e-3 and pts[:, 2].min() > -2e-3  # on the surfaces, none below the floor
    assert np.mean(cols[:, 0] == mesh.face_attributes["semantic"][tri]) > 0.98


def test_point_cloud_refuses_a_frame_of_unknown_layout(cornell, tmp_path):
    from panosuncg.preview import frame_points

    _, root, _ = cornell
    bad = tmp_path / "cb" / "odd"
    shutil.copytree(root / "cb" / "equi", bad)
    write_depth_exr(bad / "depth" / "000000.exr", np.ones((16, 48), np.float32))  # 3:1, neither layout
    (bad / "rgb" / "000000.png").unlink()
    from panosuncg.fileio import write_png

    write_png(bad / "rgb" / "000000.png", np.zeros((16, 48, 3), np.uint8))
    with pytest.raises(PanosuncgError, match="neither an equirect"):
        frame_points(tmp_path, "cb", "odd", 0)
    assert read_png(bad / "rgb" / "000000.png").shape == (16, 48, 3)


def test_build_from_own_scene_files_gives_a_checked_dataset(tmp_path):
    from panosuncg.dataset.build import build
    from panosuncg.dataset.check import check_dataset
    from panosuncg.dataset.config import load_build_config

    scans = tmp_path / "scans"
    scans.mkdir()
    shutil.copy(CORNELL, scans / CORNELL.name)
    shutil.copy(CORNELL.with_suffix(".mtl"), scans / CORNELL.with_suffix(".mtl").name)
    assert run_cli(["scene", "import", str(scans / CORNELL.name), "--out", str(tmp_path / "imported")]) == 0
    (tmp_path / "build.toml").write_text(
        '[scenes]\nfiles = ["scans/", "imported"]\n'  # a folder of meshes and an imported scene folder
        "[splits]\ntrain = 1\ntest = 1\n"
        "[trajectories]\nparams = { frames = 3, min_frames = 3, speed = 0.08, clearance = 0.15 }\n"
        '[render]\nheight = 16\nspp = 1\ndenoise = false\nmodalities = ["rgb", "depth", "semantic", "instance"]\n')
    cfg = load_build_config(tmp_path / "build.toml")
    assert cfg.scenes.count == 2 and cfg.scenes.files[1] == str((tmp_path / "imported").resolve())
    build(cfg, tmp_path / "data", workers=0)
    manifest = read_json(tmp_path / "data" / "dataset.json")
    assert manifest["splits"] == {"train": ["scene_00000"], "val": [], "test": ["scene_00001"]}
    assert set(manifest["resolved"]["sources"]) == set(cfg.scenes.files)
    meta = read_json(tmp_path / "data" / "scenes" / "scene_00000" / "scene.json")
    assert meta["generator"] == "panosuncg.scenes.import" and meta["source"]["name"] == CORNELL.name
    report = check_dataset(tmp_path / "data", samples=0)
    assert report.ok, [str(p) for p in report.problems]
    (tmp_path / "bad.toml").write_text('[scenes]\nfiles = ["nowhere/"]\n')
    with pytest.raises(PanosuncgError, match="nowhere: no such mesh file or folder"):
        load_build_config(tmp_path / "bad.toml")
