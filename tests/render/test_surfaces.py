"""Surface interactions from the triangle table (:mod:`panosuncg.render.surfaces`).

Checked: every field of the record equals Mitsuba's ``scene.ray_intersect`` bit for bit
(hits and misses, meshes with and without texture coordinates, flipped normals); a scene
with a shape that is no flat mesh, or more triangles than the cap, gets no table and
Mitsuba's own call; the path tracer
with the table renders Mitsuba's ``path`` image."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from panosuncg import scenes
from panosuncg.render.mesh import trimesh_to_mitsuba
from panosuncg.render.surfaces import intersect, surface_table, to_device
from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

FIELDS = ("t", "p", "n", "uv", "dp_du", "dp_dv", "wi", "prim_index", "time")


@pytest.fixture(scope="module")
def apartment(mi):
    """The apartment's Mitsuba dict plus two boxes near the camera, and a camera pose."""
    scene = scenes.generate_scene(1000, scenes.load_preset("apartment"))
    T = plan_trajectories(scene, 1, 1000, TrajectoryConfig(frames=4, min_frames=2))[0].T_wc[0]
    d = scenes.to_mitsuba(scene)
    # Two extra meshes: one without texture coordinates, one with flipped normals.
    box = trimesh.creation.box(extents=(0.3, 0.4, 0.5))
    box.apply_translation(T[:3, 3] + [0.0, 0.0, -0.8])
    d["extra_plain"] = trimesh_to_mitsuba(mi, box, "extra_plain")
    flipped = box.copy()
    flipped.apply_translation((0.6, 0.0, 0.0))
    props = mi.Properties()
    props["flip_normals"] = True
    m = mi.Mesh("extra_flipped", len(flipped.vertices), len(flipped.faces), props=props, has_vertex_normals=False)
    params = mi.traverse(m)
    params["vertex_positions"] = np.asarray(flipped.vertices, np.float32).ravel()
    params["faces"] = np.asarray(flipped.faces, np.uint32).ravel()
    params.update()
    d["extra_flipped"] = m
    return d, T


def random_rays(mi, scene, n: int, seed: int):
    rng = np.random.default_rng(seed)
    b = scene.bbox()
    o = rng.uniform(np.array(b.min) - 0.5, np.array(b.max) + 0.5, (n, 3))  # some outside: misses
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return mi.Ray3f(mi.Point3f(*o.T.astype(np.float32)), mi.Vector3f(*d.T.astype(np.float32)), 0.5)


def test_table_record_is_mitsubas_bit_for_bit(apartment, mi):
    import drjit as dr

    scene = mi.load_dict(apartment[0])
    table = surface_table(mi, scene)
    assert table is not None and len(table["p0"]) == sum(s.face_count() for s in scene.shapes())
    assert set(np.unique(table["flip"])) == {-1.0, 1.0}
    surfaces = to_device(mi, table)
    ray = random_rays(mi, scene, 100_000, 0)
    for coherent in (False, True):
        ours, theirs = intersect(mi, scene, surfaces, ray, coherent), scene.ray_intersect(ray, mi.RayFlags.All, coherent)
        hit = np.isfinite(np.asarray(theirs.t))
        assert 0.3 < hit.mean() < 0.99
        for f in FIELDS:
            np.testing.assert_array_equal(np.asarray(getattr(ours, f)), np.asarray(getattr(theirs, f)), err_msg=f)
        for f in ("s", "t", "n"):
            np.testing.assert_array_equal(np.asarray(getattr(ours.sh_frame, f)), np.asarray(getattr(theirs.sh_frame, f)))
        np.testing.assert_array_equal(np.asarray(dr.reinterpret_array(mi.UInt32, ours.shape)),
                                      np.asarray(dr.reinterpret_array(mi.UInt32, theirs.shape)))
        # The flipped box is hit, and its normals point inwards as Mitsuba's do.
        flipped = [s for s in scene.shapes() if s.id() == "extra_flipped"][0]
        on_flipped = np.asarray(dr.reinterpret_array(mi.UInt32, ours.shape)) == dr.reinterpret_array(mi.UInt32, mi.ShapePtr(flipped))[0]
        assert on_flipped.sum() > 0


def test_scene_with_other_shapes_falls_back_to_mitsuba(mi, box_room_scene):
    d, _, _ = box_room_scene  # its lamp is a Mitsuba rectangle, not a mesh
    scene = mi.load_dict(d)
    assert surface_table(mi, scene) is None and to_device(mi, None) is None
    scene = mi.load_dict({k: v for k, v in d.items() if k != "obj00020_004_0"})  # meshes only
    assert surface_table(mi, scene) is not None
    assert surface_table(mi, scene, max_triangles=10) is None  # too large a mesh: no table
    ray = random_rays(mi, scene, 1000, 1)
    np.testing.assert_array_equal(np.asarray(intersect(mi, scene, None, ray).t),
                                  np.asarray(scene.ray_intersect(ray, mi.RayFlags.All, False).t))


def test_path_tracer_with_the_table_renders_mitsubas_path(apartment, mi):
    from panosuncg.render import plugins
    from panosuncg.render.sensors import sensor_dict

    plugins.register(mi)
    d, T = apartment

    def load(integrator):
        s = mi.load_dict(dict(d, sensor=sensor_dict(mi, "equirect", 16, 4),
                              integrator={"type": integrator, "max_depth": 8, "rr_depth": 1}))
        s.sensors()[0].set_pose(T)
        return s

    ours, theirs = load("panosuncg_path"), load("path")
    ours.integrator().set_surfaces(to_device(mi, surface_table(mi, ours)))
    for seed in (1, 2):
        a = np.asarray(mi.render(ours, seed=seed), np.float32)
        b = np.asarray(mi.render(theirs, seed=seed), np.float32)
        assert a.mean() > 0.01
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
