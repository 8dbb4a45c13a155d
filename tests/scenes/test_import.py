"""Bring your own scene: meshes as users have them (issue 23).

The Cornell Box in tests/assets/cornell/ is the original file as distributed (public
domain, Williams College 2011): y up, relative face indices, tab-separated vertices and
an MTL ``Ke`` light. The other files are made here to reproduce one trap each.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_json, sha256_file
from panosuncg.scenes import import_mesh, load_scene
from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.geom import box
from panosuncg.scenes.importer import label_from_name, save_imported
from panosuncg.scenes.meshfile import normalise_obj
from panosuncg.testing import closed_room

CORNELL = Path(__file__).parents[1] / "assets" / "cornell" / "CornellBox-Original.obj"
WORLD_TO_YUP = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # world (x, y, z) -> glTF/OBJ (x, z, -y)


def test_normalise_obj_relative_indices_and_tabs():
    text = "v\t0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf -3/-3 -2/-2 -1/-1\nv 0 1 0\nf 1 -2 -1\n"
    out = normalise_obj(text)
    assert "\t" not in out
    assert "f 1/1 2/2 3/3" in out and "f 1 3 4" in out


def test_cornell_box_imports_with_no_flags_upright_and_lit_by_its_own_light(tmp_path):
    notes: list[str] = []
    scene = import_mesh(CORNELL, log=notes.append)
    meta = scene.meta["import"]
    assert meta["up"] == "y" and meta["unit"] == "m" and meta["floor_height"] == pytest.approx(0.0)
    assert any(n.startswith("up axis: y (detected") for n in notes)
    lo, hi = scene.mesh(include_emitters=True).bounds
    assert lo[2] == pytest.approx(0.0, abs=1e-6) and hi[2] == pytest.approx(1.99, abs=1e-3)  # upright, metres
    assert len(scene.rooms) == 1 and scene.rooms[0].ceiling_height == pytest.approx(1.99, abs=0.02)
    lights = [o for o in scene.objects if o.emission is not None]
    assert [o.name for o in lights] == ["light"] and lights[0].semantic == CLASS_ID["light"]  # no panel added
    e = np.asarray(lights[0].emission)
    assert np.allclose(e / e[0], np.array([17, 12, 4]) / 17)  # the file's Ke, colour kept
    assert float(lights[0].vertices[:, 2].min()) == pytest.approx(1.98, abs=1e-3)  # on the ceiling
    names = {o.name: o.semantic for o in scene.objects}
    assert names["backWall"] == names["leftWall"] == names["rightWall"] == CLASS_ID["wall"]
    assert names["floor"] == CLASS_ID["floor"] and names["ceiling"] == CLASS_ID["ceiling"]
    assert import_mesh(CORNELL).content_hash() == scene.content_hash()  # deterministic
    red = next(o for o in scene.objects if o.name == "leftWall")  # red wall on the left seen from the open side
    assert scene.materials[red.material].color[0] > 0.9 and float(red.vertices[:, 0].min()) < -0.98


def test_imported_folder_is_self_contained(tmp_path):
    src = tmp_path / "download"
    shutil.copytree(CORNELL.parent, src)
    scene = import_mesh(src / CORNELL.name)
    save_imported(scene, tmp_path / "a")
    shutil.rmtree(src)  # the source is gone ...
    shutil.copytree(tmp_path / "a", tmp_path / "elsewhere" / "b")  # ... and the folder moved
    shutil.rmtree(tmp_path / "a")
    meta = read_json(tmp_path / "elsewhere" / "b" / "scene.json")
    assert meta["source"]["sha256"] == sha256_file(CORNELL)  # provenance kept
    again = load_scene(tmp_path / "elsewhere" / "b")
    assert again.content_hash() == meta["hashes"]
    assert {o.name: o.emission for o in again.objects} == {o.name: o.emission for o in scene.objects}
    assert [r.area for r in again.rooms] == [r.area for r in scene.rooms]
    glb = tmp_path / "elsewhere" / "b" / "scene.glb"
    glb.write_bytes(glb.read_bytes()[:-4] + b"    ")
    with pytest.raises(PanosuncgError, match="differs from the one recorded"):
        load_scene(tmp_path / "elsewhere" / "b")


@pytest.mark.parametrize("up", ["y", "x", "-z"])
def test_up_axis_detected_and_a_wrong_one_warned(tmp_path, up):
    from panosuncg.scenes.orient import rotation

    m = closed_room()
    m.vertices = m.vertices @ rotation(up)  # world -> a file whose up is ``up``
    m.export(tmp_path / "room.ply")
    notes: list[str] = []
    scene = import_mesh(tmp_path / "room.ply", log=notes.append)
    assert scene.meta["import"]["up"] == up
    assert 10.4 < scene.rooms[0].area < 13.5  # 4 x 3 m less the bed, plus under the walls (on the floor slab)
    assert scene.rooms[0].ceiling_height == pytest.approx(2.5, abs=0.02)
    wrong = "z" if up != "z" else "y"
    notes.clear()
    try:  # a room on its side may still enclose space: then a warning with the hint is what we get
        import_mesh(tmp_path / "room.ply", up=wrong, log=notes.append)
    except PanosuncgError:
        pass
    assert any("implausible" in n and f"--up {up}" in n for n in notes)


@pytest.mark.parametrize(("factor", "unit"), [(100.0, "cm"), (1000.0, "mm")])
def test_units_detected_from_storey_height_and_scale_overrides(tmp_path, factor, unit):
    m = closed_room()
    m.vertices = m.vertices * factor
    m.export(tmp_path / "room.ply")
    scene = import_mesh(tmp_path / "room.ply")
    assert scene.meta["import"]["unit"] == unit
    assert scene.rooms[0].ceiling_height == pytest.approx(2.5, abs=0.02)
    with pytest.raises(PanosuncgError, match="no usable floor|no enclosed space"):
        import_mesh(tmp_path / "room.ply", scale=1e-5)  # the override is obeyed


def test_floor_with_a_ceiling_above_is_chosen_over_a_big_ground_plane(tmp_path):
    ground = trimesh.Trimesh(*box((-20, -20, -1.5), (20, 20, -1.4)))  # 1600 m2 below the building
    trimesh.util.concatenate([closed_room(), ground]).export(tmp_path / "site.ply")
    notes: list[str] = []
    scene = import_mesh(tmp_path / "site.ply", log=notes.append)
    assert scene.meta["import"]["floor_height"] == pytest.approx(0.0, abs=0.011)
    assert any("floor: z = 0.000 m" in n and "z = -1.40 m" in n for n in notes)
    with pytest.raises(PanosuncgError, match=r"z = -1\.40 m"):
        import_mesh(tmp_path / "site.ply", floor_height=-1.4)


def test_lights_added_only_where_a_room_has_none_and_a_small_room_is_exposed(tmp_path):
    from panosuncg.scenes.preview import render_view

    two = trimesh.util.concatenate([closed_room(2.0, 2.0, 2.5), closed_room(3.0, 3.0, 2.5, x0=4.0, bed=False)])
    lamp = trimesh.Trimesh(*box((5.2, 1.2, 2.45), (5.8, 1.8, 2.49)))
    lamp.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(emissiveFactor=[1, 1, 1]))
    ts = trimesh.Scene()
    ts.add_geometry(trimesh.Trimesh(two.vertices @ WORLD_TO_YUP.T, two.faces), node_name="rooms")
    ts.add_geometry(trimesh.Trimesh(lamp.vertices @ WORLD_TO_YUP.T, lamp.faces, visual=lamp.visual),
                    node_name="ceilingLamp")
    ts.export(tmp_path / "flat.glb")
    scene = import_mesh(tmp_path / "flat.glb")
    panels = [o for o in scene.objects if o.name.startswith("light#")]
    assert len(scene.rooms) == 2 and len(panels) == 1  # only the small room gets one
    small = min(scene.rooms, key=lambda r: r.area)
    assert 3.5 < small.area < 5.0
    c = panels[0].vertices.mean(0)
    assert abs(c[0] - small.centre[0]) < 0.3 and c[2] == pytest.approx(2.48, abs=0.01)
    eye = np.array([1.3, 1.2, 1.5])
    means = [render_view(scene, eye, np.array(t), width=48, height=36, spp=16).mean()
             for t in ((2.0, 1.0, 1.2), (0.0, 1.0, 1.2))]
    assert min(means) > 80 and max(means) < 200  # not the 19-25 of one fixed-radiance panel
    brighter = import_mesh(tmp_path / "flat.glb", light_strength=2.0)
    assert [o.emission for o in brighter.objects if o.emission][0][0] == pytest.approx(
        2 * [o.emission for o in scene.objects if o.emission][0][0])


def test_sky_light_reaches_mitsuba(tmp_path):
    from panosuncg.scenes import to_mitsuba

    closed_room().export(tmp_path / "room.ply")
    scene = import_mesh(tmp_path / "room.ply", sky=0.5)
    d = to_mitsuba(scene)
    assert d["outside_env"]["radiance"]["value"] == pytest.approx([0.45, 0.5, 0.575])
    assert "outside_env" not in to_mitsuba(import_mesh(tmp_path / "room.ply"))


def test_nan_vertices_are_reported(tmp_path):
    m = closed_room()
    v = m.vertices.copy()
    v[m.faces[-3:, 0]] = np.nan  # corners of the bed
    trimesh.Trimesh(v, m.faces, process=False).export(tmp_path / "nan.ply")
    notes: list[str] = []
    import_mesh(tmp_path / "nan.ply", log=notes.append)
    bad = int(np.isnan(v[m.faces]).any(axis=(1, 2)).sum())
    assert any(f"{bad} of {len(m.faces)} triangles use non-finite" in n for n in notes)


def test_trajectory_plan_refuses_what_scene_import_refuses(tmp_path):
    from click.testing import CliRunner

    from panosuncg.cli import cli

    trimesh.Trimesh(*box((0, 0, -0.1), (5.0, 5.0, 0.0))).export(tmp_path / "slab.ply")
    with pytest.raises(PanosuncgError) as imp:
        import_mesh(tmp_path / "slab.ply")
    res = CliRunner().invoke(cli, ["trajectory", "plan", str(tmp_path / "slab.ply"), "--out", str(tmp_path / "t")])
    assert res.exit_code != 0 and isinstance(res.exception, PanosuncgError)
    assert res.exception.message == imp.value.message


@pytest.mark.parametrize(("name", "cls"), [("backWall", "wall"), ("bed_frame", "bed"), ("picture_frame", "picture"),
                                           ("Chair_02", "chair"), ("doorFrame", "door"), ("KitchenCounter", "counter"),
                                           ("tableLamp", "table"), ("Wallpaper", None), ("bedside", None),
                                           ("sofas", "sofa"), ("HTMLTable", "table")])
def test_labels_from_node_names_whole_words(name, cls):
    assert label_from_name(name)[0] == (CLASS_ID[cls] if cls else 0)


def test_planner_in_a_small_room_names_the_binding_limit_and_its_suggestion_works(tmp_path):
    import re

    from panosuncg.trajectories import Planner, TrajectoryConfig

    closed_room(2.0, 2.0, 2.5, bed=False).export(tmp_path / "small.ply")
    mesh = import_mesh(tmp_path / "small.ply").mesh()
    with pytest.raises(PanosuncgError, match=r"\(min_frames - 1\) x speed / fps = 9 x 0.5 / 5 = 0.90 m") as err:
        Planner(mesh, TrajectoryConfig()).plan(1, 0)
    msg = err.value.message
    assert "binding limit: " in msg and "--clearance" in msg and "--speed" in msg and "--min-frames" in msg
    speed, clearance = map(float, re.search(r"e\.g\. --speed ([\d.]+) --clearance ([\d.]+)", msg).groups())
    trajs = Planner(mesh, TrajectoryConfig(speed=speed, clearance=clearance)).plan(1, 0)
    assert len(trajs[0]) >= 10
    with pytest.raises(PanosuncgError, match=r"relax it with --clearance 0\.[0-9]+ or less"):
        Planner(mesh, TrajectoryConfig(clearance=1.05, height_range=(1.2, 1.3)))


def test_big_mesh_is_planned_on_a_simplified_copy_with_its_error_added(tmp_path, monkeypatch):
    from click.testing import CliRunner

    from panosuncg.cli import cli
    from panosuncg.trajectories import planner

    m = import_mesh(CORNELL).mesh(include_emitters=True)  # single-sided surfaces, like a scan
    v, f = m.vertices, m.faces
    while len(f) < 12_000:  # a scan-like density: split the largest triangles
        big = np.argsort(-trimesh.triangles.area(v[f]))[: len(f) // 2 + 1]
        v, f = trimesh.remesh.subdivide(v, f, face_index=big)
    dense = trimesh.Trimesh(v, f)
    small, err = planner.simplify_for_planning(dense, max_triangles=len(f) // 2)
    assert 0 < len(small.faces) <= len(f) // 2 and 0 < err < 0.2
    _, dist, _ = trimesh.proximity.closest_point(small, dense.vertices[::7])
    assert dist.max() <= err
    dense.export(tmp_path / "dense.ply")
    monkeypatch.setattr(planner, "PLAN_TRIANGLES", int(0.9 * len(f)))
    res = CliRunner().invoke(cli, ["trajectory", "plan", str(tmp_path / "dense.ply"), "--count", "1", "--no-plot",
                                   "--out", str(tmp_path / "t"), "--speed", "0.08", "--clearance", "0.05",
                                   "--frames", "6"])
    assert res.exit_code == 0, res.output
    assert "planning on a simplified copy" in res.stderr and "planned trajectory 1/1" in res.stderr
    clearance = read_json(tmp_path / "t" / "traj_00" / "trajectory.json")["config"]["clearance"]
    assert 0.05 < clearance < 0.05 + err


@pytest.mark.parametrize("mode", ["MASK", "OPAQUE"])
def test_gltf_alpha_mask_is_cut_out_for_every_pass(tmp_path, mode):
    from PIL import Image

    room = closed_room(bed=False)
    rgba = np.full((16, 16, 4), 255, np.uint8)
    rgba[:, :8, 3] = 0  # the left half of the leaf texture is transparent
    mat = trimesh.visual.material.PBRMaterial(baseColorTexture=Image.fromarray(rgba), alphaMode=mode, alphaCutoff=0.5)
    # a 1 x 1 m horizontal "leaf" card at 1.2 m; u runs along world x
    v = np.array([[1, 1, 1.2], [2, 1, 1.2], [2, 2, 1.2], [1, 2, 1.2]], float)
    leaf = trimesh.Trimesh(v @ WORLD_TO_YUP.T, [[0, 1, 2], [0, 2, 3]], process=False,
                           visual=trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]], material=mat))
    ts = trimesh.Scene()
    ts.add_geometry(trimesh.Trimesh(room.vertices @ WORLD_TO_YUP.T, room.faces), node_name="room")
    ts.add_geometry(leaf, node_name="foliage")
    ts.export(tmp_path / "plant.glb")
    scene = import_mesh(tmp_path / "plant.glb")
    obj = next(o for o in scene.objects if o.name == "foliage")
    assert obj.semantic == CLASS_ID["plant"]
    t = obj.vertices[obj.faces].astype(np.float64)
    area = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum() / 2
    mesh = scene.mesh()
    o = np.array([[1.25, 1.5, 0.5], [1.75, 1.5, 0.5]])  # below the transparent and the opaque half
    locs, idx, _ = mesh.ray.intersects_location(o, np.tile([0.0, 0.0, 1.0], (2, 1)), multiple_hits=False)
    up = dict(zip(idx.tolist(), locs[:, 2].tolist(), strict=True))
    assert up[1] == pytest.approx(1.2, abs=1e-4)  # the opaque half stops the ray
    if mode == "MASK":
        assert area == pytest.approx(0.5, abs=0.02) and up[0] == pytest.approx(2.5, abs=1e-4)  # through to the ceiling
        assert scene.materials[obj.material].texture.shape[2] == 3
    else:
        assert area == pytest.approx(1.0, abs=1e-6) and up[0] == pytest.approx(1.2, abs=1e-4)


def test_import_refuses_past_the_triangle_limit_with_a_hint(tmp_path, monkeypatch):
    from panosuncg.scenes import importer

    closed_room().export(tmp_path / "room.ply")
    monkeypatch.setattr(importer, "MAX_TRIANGLES", 50)
    with pytest.raises(PanosuncgError, match=r"84 triangles exceed the import limit of 50.*decimate"):
        import_mesh(tmp_path / "room.ply")
