"""Daylight: the sky the window panels show (Dr.Jit texture = numpy reference), the sun
through a window opening (irradiance, direction and shadow against geometry), an unbiased
choice of the sun, and the per-scene seeding and config switch."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from panosuncg import scenes
from panosuncg._mitsuba import mitsuba
from panosuncg.geometry.equirect import equirect_rays
from panosuncg.geometry.poses import level_camera_rotation
from panosuncg.render.integrator import light_grid
from panosuncg.render.renderer import FrameRenderer, RenderSettings
from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.daylight import LUMA, _hemisphere, draw_daylight, scene_daylight, sky_numpy
from panosuncg.scenes.mitsuba import sky_panel
from panosuncg.trajectories import TrajectoryConfig, plan_trajectories


def _daylight(seed: int, overcast: float = 0.0):
    return draw_daylight(np.random.default_rng(seed), (20.0, 50.0), overcast, 1.3, 8.0)


def test_sky_texture_is_the_numpy_sky_and_has_the_configured_mean():
    mi = mitsuba()
    dl = _daylight(4)
    eye = np.array([1.0, 2.0, 1.5])
    rng = np.random.default_rng(0)
    p = eye + np.column_stack([np.full(500, 2.0), rng.uniform(-3, 3, 500), rng.uniform(-2, 2, 500)])
    si = mi.SurfaceInteraction3f()
    si.p = mi.Point3f(*p.T.astype(np.float32))
    got = np.array(sky_panel(mi, dl, eye).eval(si)).T
    d = (p - eye) / np.linalg.norm(p - eye, axis=1, keepdims=True)
    np.testing.assert_allclose(got, sky_numpy(dl, d), rtol=2e-4, atol=1e-6)
    dirs, w = _hemisphere()
    mean = (sky_numpy(dl, dirs) @ LUMA * w).sum() / (2 * np.pi) / dl.glass
    assert mean == pytest.approx(1.3, rel=1e-3)
    np.testing.assert_allclose(got[d[:, 2] < 0], np.tile(np.multiply(dl.ground_rgb, dl.glass), (int((d[:, 2] < 0).sum()), 1)),
                               rtol=1e-5)  # below the horizon: the lit ground
    assert (got @ LUMA)[d[:, 2] > 0.3].std() > 0.01  # the sky varies with direction
    assert max(_daylight(4, overcast=1.0).sun_irradiance) == 0.0 and min(dl.sun_irradiance) > 0


def _quad(mi, name, corners, bsdf, emitter=None):
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    if emitter is not None:
        props["emitter"] = mi.load_dict(emitter)
    m = mi.Mesh(name, 4, 2, props=props, has_vertex_normals=False)
    params = mi.traverse(m)
    params["vertex_positions"] = np.asarray(corners, np.float32).ravel()
    params["faces"] = np.array([0, 1, 2, 0, 2, 3], np.uint32)
    params.update()
    return m


def _skylight_room(mi, sun_to: np.ndarray, irradiance: float) -> tuple[dict, dict]:
    """Floor z = 0 (albedo 0.5), a roof z = 2 with a 1 m hole over the origin, a dim
    'outside' panel above the hole (the portal), and the sun."""
    grey = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}}
    black = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}}
    d = {"type": "scene",
         "obj00001_002_0": _quad(mi, "obj00001_002_0", [(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)], grey)}
    roof = [((-4, -4), (4, -0.5)), ((-4, 0.5), (4, 4)), ((-4, -0.5), (-0.5, 0.5)), ((0.5, -0.5), (4, 0.5))]
    for k, ((x0, y0), (x1, y1)) in enumerate(roof):
        key = f"obj00002_001_{k}"
        d[key] = _quad(mi, key, [(x0, y0, 2), (x0, y1, 2), (x1, y1, 2), (x1, y0, 2)], grey)  # facing down
    key = f"obj00003_{CLASS_ID['outside']:03d}_0"
    d[key] = _quad(mi, key, [(-0.8, -0.8, 2.3), (-0.8, 0.8, 2.3), (0.8, 0.8, 2.3), (0.8, -0.8, 2.3)], black,
                   {"type": "area", "radiance": {"type": "rgb", "value": [1e-4] * 3}})
    d[scenes.mitsuba.SUN] = {"type": "directional", "direction": list(-sun_to),
                             "irradiance": {"type": "rgb", "value": [irradiance] * 3}}
    return d, scenes.shape_labels(d)


def test_sun_shines_through_the_portal_and_is_shadowed_by_the_roof():
    mi = mitsuba()
    sun = np.array([0.4, 0.0, 1.0]) / np.hypot(0.4, 1.0)
    d, labels = _skylight_room(mi, sun, 2.0)
    r = FrameRenderer(d, labels, RenderSettings(height=48, spp=64, max_depth=2, denoise=False,
                                                modalities=("rgb", "depth")))
    assert r.sun is not None
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = level_camera_rotation(0.0), (0.0, 0.0, 1.0)
    f = r.render(T, 1)
    rgb = r.rgb(T, 1)
    dirs = equirect_rays(48, dtype=torch.float64).numpy() @ T[:3, :3].T
    p = T[:3, 3] + f["depth"][..., None] * dirs
    floor = (f["depth"] > 0) & (np.abs(p[..., 2]) < 1e-3)
    # Lit where the ray to the sun crosses z = 2 inside the hole: x + 0.8 in (-0.5, 0.5), |y| < 0.5.
    q = p[..., :2] + (2.0 / sun[2]) * sun[:2]
    inside = floor & (np.abs(q) < 0.4).all(-1)
    outside = floor & ((np.abs(q) > 0.6).any(-1)) & (np.hypot(*p[..., :2].transpose(2, 0, 1)) < 3)
    assert inside.sum() > 20 and outside.sum() > 200
    expect = 0.5 / np.pi * 2.0 * sun[2]
    np.testing.assert_allclose(rgb[inside].mean(0), expect, rtol=0.03)
    assert rgb[outside].mean() < 0.01 * expect  # the roof casts its shadow


@pytest.mark.slow
def test_choosing_the_sun_by_voxel_keeps_the_mean():
    scene = scenes.generate_scene(3, scenes.load_preset("apartment"))
    assert scene_daylight(scene).cloudiness < 0.5
    d = scenes.to_mitsuba(scene)
    T = plan_trajectories(scene, 3, 0, TrajectoryConfig(frames=4, min_frames=2))[2].T_wc[0]
    s = RenderSettings(height=24, spp=256, denoise=False, modalities=("rgb",))
    r = FrameRenderer(d, scenes.shape_labels(d), s)
    mi = r.mi
    grid = light_grid(mi, r.scene, sun=r.sun)
    sun_share = grid["pmf"].reshape(-1, grid["n"])[:, -1]
    assert sun_share.max() > 0.3 and sun_share.min() < 0.05  # the sun chosen where it shines
    a = np.mean([r.rgb(T, k).mean() for k in range(2)])
    r.scene.integrator().set_light_grid(light_grid(mi, r.scene, sun=r.sun, uniform_fraction=1.0))
    b = np.mean([r.rgb(T, k + 10).mean() for k in range(2)])
    assert a == pytest.approx(b, rel=0.03)


def test_daylight_is_per_scene_seeded_and_switchable():
    cfg = scenes.load_preset("apartment")
    s1, s2 = scenes.generate_scene(5, cfg), scenes.generate_scene(6, cfg)
    a, b = scene_daylight(s1), scene_daylight(s2)
    assert a is not None and (a.sun_elevation, a.sun_azimuth) == (scene_daylight(s1).sun_elevation,
                                                                  scene_daylight(s1).sun_azimuth)
    assert (a.sun_elevation, a.sun_azimuth) != (b.sun_elevation, b.sun_azimuth)
    assert cfg.lighting.sun_elevation[0] <= a.sun_elevation <= cfg.lighting.sun_elevation[1]
    tiny = scenes.generate_scene(5, scenes.load_preset("tiny"))
    assert scene_daylight(tiny) is None and scenes.mitsuba.SUN not in scenes.to_mitsuba(tiny)
