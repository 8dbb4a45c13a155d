"""Procedural scenes: config validation, determinism, reachability, intersections, lighting,
labels, files (scene.json / scene.glb / ply / obj), import, Mitsuba conversion, CLI."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from panosuncg.errors import PanosuncgError
from panosuncg.scenes import (
    CLASS_ID,
    CLASSES,
    class_table,
    export_mesh,
    generate_scene,
    import_mesh,
    load_config,
    load_preset,
    load_scene,
    preset_names,
    save_scene,
    shape_labels,
    to_mitsuba,
)
from panosuncg.scenes.classes import STRUCTURE
from panosuncg.scenes.geom import box, world_uv
from panosuncg.scenes.layout import generate_plan
from panosuncg.scenes.model import SceneObject
from panosuncg.scenes.validate import (
    free_space_map,
    instance_solids,
    intersections,
    unreachable_rooms,
)

FURNITURE_CLASSES = {"bed", "chair", "table", "desk", "sofa", "bookshelf", "book", "cabinet", "wardrobe", "counter",
                     "lamp", "tv", "monitor", "picture", "rug", "plant", "box", "nightstand", "toilet", "sink",
                     "bathtub", "refrigerator", "clutter"}


@pytest.fixture(scope="module")
def tiny():
    return load_preset("tiny")


@pytest.fixture(scope="module")
def apartments():
    """A few default-preset scenes, shared by the geometric tests."""
    return [generate_scene(seed) for seed in (0, 3, 11)]


# ----------------------------------------------------------------------------- config


def test_presets_load_and_are_distinct():
    names = preset_names()
    assert {"tiny", "studio", "apartment", "large"} <= set(names)
    cfgs = {n: load_preset(n) for n in names}
    assert cfgs["tiny"].layout.rooms[1] <= 2 and cfgs["large"].layout.rooms[0] >= 5
    assert cfgs["studio"].layout.rooms == (1, 1)
    assert len({c.model_dump_json() for c in cfgs.values()}) == len(cfgs)


@pytest.mark.parametrize(
    ("toml", "key"),
    [
        ("[layout]\nroomz = [1, 2]\n", "layout.roomz"),
        ("[layout]\nrooms = 'three'\n", "layout.rooms"),
        ("[layout]\nrooms = [0, 2]\n", "layout.rooms"),
        ("[layout]\nwall_thickness = [-0.1, 0.2]\n", "layout.wall_thickness"),
        ("[layout]\nceiling_height = [3.0, 2.5]\n", "ceiling_height"),
        ("[materials]\ntexture_px = 100\n", "materials.texture_px"),
        ("[lighting]\nceiling_radiance = -1\n", "lighting.ceiling_radiance"),
        ("colour = 'red'\n", "colour"),
    ],
)
def test_bad_config_names_the_key(tmp_path, toml, key):
    path = tmp_path / "bad.toml"
    path.write_text(toml)
    with pytest.raises(PanosuncgError) as err:
        load_config(path)
    msg = str(err.value)
    assert key in msg and str(path) in msg and "\n" not in msg


def test_unknown_preset_lists_available():
    with pytest.raises(PanosuncgError, match="available: .*apartment"):
        load_preset("castle")


def test_invalid_toml_is_one_clear_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[layout\nrooms = 1")
    with pytest.raises(PanosuncgError, match="invalid TOML"):
        load_config(path)


# ----------------------------------------------------------------------------- determinism


def test_same_seed_identical_different_seed_different(tiny):
    a, b, c = generate_scene(7, tiny), generate_scene(7, tiny), generate_scene(8, tiny)
    assert a.content_hash() == b.content_hash()
    for oa, ob in zip(a.objects, b.objects, strict=True):
        assert np.array_equal(oa.vertices, ob.vertices) and np.array_equal(oa.uv, ob.uv)
    for ma, mb in zip(a.materials, b.materials, strict=True):
        assert (ma.texture is None and mb.texture is None) or np.array_equal(ma.texture, mb.texture)
    hc = c.content_hash()
    assert hc["geometry"] != a.content_hash()["geometry"] and hc["textures"] != a.content_hash()["textures"]


def test_identical_across_processes(tiny):
    """No dependence on Python's per-process hash seed or on generation order."""
    import json
    import os
    import subprocess
    import sys

    code = ("import json; from panosuncg.scenes import generate_scene, load_preset; "
            "print(json.dumps(generate_scene(9, load_preset('tiny')).content_hash()))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONHASHSEED": "12345"}).stdout
    generate_scene(3, tiny)  # another scene first in this process
    assert json.loads(out) == generate_scene(9, tiny).content_hash()


def test_scenes_match_the_recorded_hashes():
    """Refactors keep scenes byte-identical: a few presets and seeds against hashes recorded before."""
    from panosuncg.fileio import read_json
    from panosuncg.scenes.scene import library_versions

    rec = read_json(Path(__file__).parents[1] / "assets" / "scene_hashes.json")
    changed = {k: (v, library_versions().get(k)) for k, v in rec["libraries"].items() if library_versions().get(k) != v}
    for key, hashes in rec["hashes"].items():
        preset, seed = key.split("/")
        assert generate_scene(int(seed), load_preset(preset)).content_hash() == hashes, (key, changed)


def test_save_load_regenerates_bit_identically(tmp_path, apartments):
    scene = apartments[0]
    save_scene(scene, tmp_path / "s")
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["scene.glb", "scene.json"]
    again = load_scene(tmp_path / "s")
    assert again.content_hash() == scene.content_hash()
    assert again.meta == scene.meta


def test_load_detects_tampered_scene_json(tmp_path, tiny):
    import json

    save_scene(generate_scene(2, tiny), tmp_path)
    meta = json.loads((tmp_path / "scene.json").read_text())
    meta["seed"] = 3
    (tmp_path / "scene.json").write_text(json.dumps(meta))
    with pytest.raises(PanosuncgError, match="differs from the recorded hashes"):
        load_scene(tmp_path)


def test_load_names_the_library_that_changed(tmp_path, tiny):
    """A new manifold3d once triangulated the walls differently: say which library differs."""
    import json

    scene = generate_scene(2, tiny)
    assert set(scene.meta["libraries"]) == {"numpy", "scipy", "shapely", "manifold3d", "trimesh"}
    save_scene(scene, tmp_path)
    meta = json.loads((tmp_path / "scene.json").read_text())
    meta["hashes"] = {k: "0" * len(v) for k, v in meta["hashes"].items()}  # as if made elsewhere
    meta["libraries"]["manifold3d"] = "0.0.1"
    (tmp_path / "scene.json").write_text(json.dumps(meta))
    with pytest.raises(PanosuncgError, match=r"made with manifold3d 0\.0\.1 \(now \d"):
        load_scene(tmp_path)
    del meta["libraries"]  # scene.json of an older version: no versions to compare
    (tmp_path / "scene.json").write_text(json.dumps(meta))
    with pytest.raises(PanosuncgError, match="another platform"):
        load_scene(tmp_path)


def test_explicit_room_types_and_density(tmp_path):
    path = tmp_path / "flat.toml"
    path.write_text('[layout]\nroom_types = ["kitchen", "bathroom"]\n[furniture]\ndensity = 0.0\n')
    cfg = load_config(path)
    assert cfg.name == "flat"
    scene = generate_scene(1, cfg)
    assert [r.type for r in scene.rooms] == ["kitchen", "bathroom"]
    sparse = sum(o.semantic not in STRUCTURE for o in scene.objects)
    dense = generate_scene(1, cfg.model_copy(update={"furniture": cfg.furniture.model_copy(update={"density": 2.0})}))
    assert sum(o.semantic not in STRUCTURE for o in dense.objects) > sparse


def test_variety_of_plans():
    """Layouts alone (fast): room counts in range, L-shaped rooms and every room type occur."""
    cfg = load_preset("apartment").layout
    counts, types, l_shaped, windows = set(), set(), 0, 0
    for seed in range(30):
        plan = generate_plan(np.random.Generator(np.random.PCG64([seed, 0])), cfg)
        counts.add(len(plan.rooms))
        types |= {r.type for r in plan.rooms}
        l_shaped += sum(len(r.polygon) == 6 for r in plan.rooms)
        windows += len(plan.windows)
        assert cfg.ceiling_height[0] <= plan.height <= cfg.ceiling_height[1]
        assert all(d.width >= 0.9 and d.height >= 2.0 for d in plan.doors)
        assert len([d for d in plan.doors if d.rooms[1] >= 0]) >= len(plan.rooms) - 1
    assert counts <= set(range(cfg.rooms[0], cfg.rooms[1] + 1)) and len(counts) >= 3
    assert {"living_room", "bedroom", "kitchen", "bathroom", "office"} <= types
    assert l_shaped >= 3 and windows >= 30


# ----------------------------------------------------------------------------- geometry


def test_every_room_reachable_on_free_space_map(apartments, tiny):
    for scene in [*apartments, generate_scene(4, tiny)]:
        fs = free_space_map(scene)
        assert unreachable_rooms(scene, fs, clearance=0.35) == [], scene.meta["seed"]


def test_free_space_from_polygons_clearance_components_and_routes():
    from shapely.geometry import box as sbox

    from panosuncg.scenes.freespace import FreeSpace, least_cost_paths

    # A 4 x 2 m room (with an alcove, so the grid reaches past its walls) split by a wall
    # with a 0.6 m gap at y in [1.4, 2.0].
    floor = sbox(0, 0, 4, 2).union(sbox(0, 2, 0.5, 3))
    fs = FreeSpace.from_polygons(floor, sbox(1.9, 0, 2.1, 1.4), 0.1, 0.0, 2.0)
    assert fs.shape == (30, 40) and fs.x[0] == pytest.approx(0.05) and fs.y[-1] == pytest.approx(2.95)
    assert not fs.walkable[fs.nearest_cell((2.0, 2.5))]
    assert fs.obstacle[fs.nearest_cell((2.0, 0.5))] and not fs.free[fs.nearest_cell((2.0, 0.5))]
    assert fs.dist[fs.nearest_cell((1.05, 1.05))] == pytest.approx(0.9)  # to the wall's first cell, x = 1.95
    np.testing.assert_allclose(fs.to_world(np.array(fs.nearest_cell((3.27, 0.52)))), (3.25, 0.55))
    both = (fs.nearest_cell((0.5, 0.5)), fs.nearest_cell((3.5, 0.5)))
    comp = fs.components(0.2)
    assert comp[both[0]] == comp[both[1]] > 0  # joined through the gap
    comp = fs.components(0.35)
    assert comp[both[0]] != comp[both[1]]  # the gap is too narrow for 0.35 m
    mcp, costs = least_cost_paths(np.where(fs.free, 1.0, np.inf), [both[0]])
    path = np.asarray(mcp.traceback(both[1]))
    assert np.isfinite(costs[both[1]]) and fs.to_world(path)[:, 1].max() > 1.4  # through the gap


def test_reachability_check_detects_a_blocked_door(apartments):
    scene = apartments[0]
    door = next(d for d in scene.doors if d.rooms[1] >= 0)
    c = np.array(door.center)
    wall = box((c[0] - 0.8, c[1] - 0.8, 0.0), (c[0] + 0.8, c[1] + 0.8, 2.5))
    v, f, uv = world_uv(*wall, 1.0)
    blocked = dataclasses.replace(scene, objects=[*scene.objects, SceneObject("box#9999/x", CLASS_ID["box"], 9999, v, f, uv, 0)])
    assert unreachable_rooms(blocked) != []


def test_no_object_object_or_object_wall_intersections(apartments, tiny):
    for scene in [*apartments, generate_scene(5, tiny)]:
        assert intersections(scene) == [], scene.meta["seed"]


def test_intersection_check_detects_overlap(apartments):
    scene = apartments[1]
    sofa = next(o for o in scene.objects if o.semantic == CLASS_ID["sofa"])
    moved = dataclasses.replace(sofa, instance=9999, vertices=sofa.vertices + np.float32([0.2, 0.1, 0.0]))
    hits = intersections(dataclasses.replace(scene, objects=[*scene.objects, moved]))
    assert any(9999 in (a, b) and sofa.instance in (a, b) for a, b, _ in hits)


def test_furniture_parts_are_closed_solids(apartments):
    scene = apartments[2]
    furniture = {o.instance for o in scene.objects if o.semantic not in STRUCTURE}
    solids = instance_solids(scene, classes={CLASS_ID[c] for c in FURNITURE_CLASSES})
    assert furniture == set(solids)
    assert all(s.volume() > 0 for s in solids.values())


def test_rooms_furnished_by_type(apartments):
    classes_seen = set()
    for scene in apartments:
        for room in scene.rooms:
            poly = Polygon(room.interior)
            inside = {o.semantic for o in scene.objects if o.semantic not in STRUCTURE
                      and poly.contains(Point(o.vertices[:, :2].mean(0)))}
            classes_seen |= inside
            assert len(inside) >= 2, (scene.meta["seed"], room.type)
        assert 2.4 <= scene.rooms[0].ceiling_height <= 3.2
    assert len(classes_seen) >= 12


def test_every_room_lit_by_ceiling_emitters(apartments):
    for scene in apartments:
        lights = [o for o in scene.objects if o.emission is not None and o.semantic == CLASS_ID["light"]]
        for room in scene.rooms:
            poly = Polygon(room.interior)
            mine = [o for o in lights if poly.contains(Point(o.vertices[:, :2].mean(0)))]
            assert mine, room.type
            for o in mine:
                tri = o.vertices[o.faces]
                n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
                assert np.all(n[:, 2] < 0) and max(o.emission) > 0  # emitting downwards
                assert np.all(o.vertices[:, 2] < room.ceiling_height)
        views = [o for o in scene.objects if o.semantic == CLASS_ID["outside"]]
        assert views and all(o.emission for o in views)
        inside = unary_union(scene.floor_polygons())
        for o in views:  # window views stay outside the building, L-shaped outlines included
            assert not any(inside.intersects(LineString(t[:, :2])) for t in o.vertices[o.faces])


def test_uvs_labels_and_class_table(apartments):
    ids = [i for i, _ in CLASSES]
    assert ids == list(range(len(ids))) and CLASSES[0][1] == "unknown"
    assert class_table()[1] == {"id": 1, "name": "wall"}
    scene = apartments[0]
    pattern = re.compile(r"^[a-z_]+#\d+/\w+$")
    for o in scene.objects:
        assert o.uv.shape == (len(o.vertices), 2) and o.uv.dtype == np.float32 and np.isfinite(o.uv).all()
        assert o.vertices.dtype == np.float32 and o.faces.dtype == np.int32 and o.faces.max() < len(o.vertices)
        assert o.semantic in ids[1:] and o.instance >= 1 and pattern.match(o.name)
        assert 0 <= o.material < len(scene.materials)
    # one instance never spans two classes
    pairs = {(o.instance, o.semantic) for o in scene.objects}
    assert len(pairs) == len({i for i, _ in pairs})
    mesh = scene.mesh()
    sem, inst = scene.face_labels()
    assert len(sem) == len(mesh.faces) and np.array_equal(mesh.face_attributes["semantic"], sem)
    # world-scale UVs: texel density uniform -> UV edge length / world edge length = 1 / texture_size_m
    o = next(o for o in scene.objects if o.semantic == CLASS_ID["floor"])
    tri, tuv = o.vertices[o.faces], o.uv[o.faces]
    ratio = np.linalg.norm(tuv[:, 1] - tuv[:, 0], axis=1) / np.linalg.norm(tri[:, 1] - tri[:, 0], axis=1)
    np.testing.assert_allclose(ratio, 1 / scene.materials[o.material].texture_size_m, rtol=1e-4)


def test_textures_vary_and_are_textured(apartments):
    for scene in apartments:
        textured = [m for m in scene.materials if m.texture is not None]
        assert len(textured) >= 0.9 * len(scene.materials)
        assert all(m.texture.dtype == np.uint8 and m.texture.shape[2] == 3 for m in textured)
        assert np.mean([m.texture.std() for m in textured]) > 3  # not flat colours
    walls = [tuple(m.color) for s in apartments for m in s.materials if m.name.startswith("wall")]
    assert len(set(walls)) == len(walls)


# ----------------------------------------------------------------------------- files


def test_glb_opens_in_trimesh_y_up_with_labels(tmp_path, tiny):
    import trimesh

    scene = generate_scene(1, tiny)
    save_scene(scene, tmp_path)
    loaded = trimesh.load(tmp_path / "scene.glb")
    assert len(loaded.graph.nodes_geometry) == len(scene.objects)
    assert {o.name for o in scene.objects} == set(loaded.graph.nodes_geometry)
    top = max(float(np.max(o.vertices[:, 2])) for o in scene.objects)
    assert loaded.bounds[1][1] == pytest.approx(top, abs=1e-5)  # glTF y = world z
    geom = loaded.geometry[scene.objects[0].name]
    assert geom.metadata["semantic"] == scene.objects[0].semantic
    assert geom.visual.uv is not None


def test_export_ply_obj_and_import_roundtrip(tmp_path, tiny):
    import trimesh

    scene = generate_scene(3, tiny)
    save_scene(scene, tmp_path / "s")
    export_mesh(scene, tmp_path / "s.ply")
    export_mesh(scene, tmp_path / "s.obj")
    ply = trimesh.load(tmp_path / "s.ply")
    assert len(ply.faces) == sum(len(o.faces) for o in scene.objects)
    imported = import_mesh(tmp_path / "s" / "scene.glb")
    sa, _ = scene.face_labels(include_emitters=True)
    sb, _ = imported.face_labels(include_emitters=True)
    assert np.array_equal(np.bincount(sa, minlength=len(CLASSES)), np.bincount(sb, minlength=len(CLASSES)))
    assert imported.mesh().bounds[0][2] == pytest.approx(0.0, abs=1e-5)
    assert imported.rooms and sum(o.emission is not None for o in imported.objects) > 0
    from_obj = import_mesh(tmp_path / "s.obj", up="z")  # OBJ: labels from group names
    assert {o.semantic for o in from_obj.objects} >= {CLASS_ID["wall"], CLASS_ID["floor"], CLASS_ID["bed"]} & {
        o.semantic for o in scene.objects}
    from panosuncg.fileio import read_json
    from panosuncg.scenes.importer import save_imported

    save_imported(imported, tmp_path / "imp")
    again = load_scene(tmp_path / "imp")
    assert again.content_hash() == read_json(tmp_path / "imp" / "scene.json")["hashes"]
    before = {o.name: o.vertices for o in imported.objects}
    assert len(before) == len(again.objects) and all(np.array_equal(o.vertices, before[o.name]) for o in again.objects)


def test_import_rejects_no_floor_and_no_enclosure(tmp_path):
    import trimesh

    trimesh.Trimesh(*box((0, 0, 0), (0.1, 4.0, 2.5))).export(tmp_path / "wall.ply")
    with pytest.raises(PanosuncgError, match="no usable floor"):
        import_mesh(tmp_path / "wall.ply", up="z")
    trimesh.Trimesh(*box((0, 0, -0.1), (5.0, 5.0, 0.0))).export(tmp_path / "slab.ply")
    with pytest.raises(PanosuncgError, match="no enclosed space"):
        import_mesh(tmp_path / "slab.ply")
    (tmp_path / "junk.glb").write_bytes(b"not a mesh")
    with pytest.raises(PanosuncgError, match="cannot load mesh"):
        import_mesh(tmp_path / "junk.glb")


# ----------------------------------------------------------------------------- Mitsuba


def test_to_mitsuba_labels_and_exposure(tiny):
    from panosuncg.scenes.preview import render_view

    scene = generate_scene(6, tiny)
    d = to_mitsuba(scene)
    labels = shape_labels(d)
    assert len(labels) == len(scene.objects)
    assert {v for v in labels.values()} == {(o.semantic, o.instance) for o in scene.objects}
    room = scene.rooms[0]
    eye = np.array([*room.centre, 1.5])
    far = np.asarray(room.interior)[np.argmax(np.linalg.norm(np.asarray(room.interior) - eye[:2], axis=1))]
    img = render_view(scene, eye, np.array([*far, 1.2]), width=48, height=36, spp=16, mitsuba_dict=d)
    assert 60 < img.mean() < 190
    assert (img.max(-1) >= 255).mean() < 0.05


def test_shape_keys_round_trip_and_other_ids_are_skipped():
    from panosuncg.scenes.shapekeys import parse_shape_key, shape_key

    key = shape_key(123, 7, 4)
    assert key == "obj00123_007_4" and parse_shape_key(key) == (7, 123)
    assert parse_shape_key("sensor") is None and parse_shape_key("obj1_2_3") is None
    assert shape_labels([key, "sun", shape_key(5, 2, 0)]) == {key: (7, 123), "obj00005_002_0": (2, 5)}


# ----------------------------------------------------------------------------- CLI


def test_cli_generate_export_preview(tmp_path):
    from panosuncg.cli import cli

    run = CliRunner()
    res = run.invoke(cli, ["scene", "generate", "--seed", "3", "--preset", "tiny", "--out", str(tmp_path / "s")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "s" / "scene.json").exists() and (tmp_path / "s" / "scene.glb").exists()
    res = run.invoke(cli, ["scene", "export", str(tmp_path / "s"), "--out", str(tmp_path / "s.ply")])
    assert res.exit_code == 0 and (tmp_path / "s.ply").stat().st_size > 0
    res = run.invoke(cli, ["scene", "preview", str(tmp_path / "s"), "--renders", "0", "--out", str(tmp_path / "p")])
    assert res.exit_code == 0 and (tmp_path / "p" / "plan.png").stat().st_size > 1000


def test_cli_bad_preset_is_one_line_error(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", "from panosuncg.cli import main; main()", "scene", "generate",
                        "--seed", "1", "--preset", "nope", "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr.strip().count("\n") == 0 and "unknown scene preset" in r.stderr
