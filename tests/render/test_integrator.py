"""The ``panosuncg_path`` integrator: Mitsuba's path estimator, lights chosen per voxel.

Checked: with the uniform choice it reproduces Mitsuba's ``path`` image bit for bit; the
voxel grid is a valid distribution that favours the light of the room a point is in;
with the grid the image keeps its mean (unbiased) and has less noise in a multi-room
apartment; sampling the chosen emitter from the integrator's own triangle table gives
Mitsuba's emitter samples and the same image."""

from __future__ import annotations

import numpy as np
import pytest

from panosuncg import scenes
from panosuncg._mitsuba import mitsuba
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import linear_to_srgb8
from panosuncg.render.integrator import emitter_triangles, light_grid
from panosuncg.render.renderer import RenderSettings
from panosuncg.render.sensors import sensor_dict
from panosuncg.trajectories import TrajectoryConfig, plan_trajectories


@pytest.fixture(scope="module")
def apartment():
    """A 2-room apartment (4 emitters: two ceiling panels, two window views) and a pose.

    ``rooms = (2, 5)``, the preset's former range, keeps the small plan these tests were
    written for (the preset now makes homes of 4-10 rooms). Without the sun: these tests
    compare with Mitsuba's own integrator and sampling, which see a directional sun blocked
    by the window panels (the sun is tested in test_daylight)."""
    cfg = scenes.load_preset("apartment")
    cfg = cfg.model_copy(update={"layout": cfg.layout.model_copy(update={"rooms": (2, 5)})})
    scene = scenes.generate_scene(1000, cfg)
    T = plan_trajectories(scene, 1, 1000, TrajectoryConfig(frames=4, min_frames=2))[0].T_wc[0]
    d = scenes.to_mitsuba(scene)
    d.pop(scenes.mitsuba.SUN, None)
    return scene, d, T


def load(d: dict, T: np.ndarray, integrator: str, height: int = 16, spp: int = 4):
    mi = mitsuba()
    from panosuncg.render import plugins

    plugins.register(mi)
    d = dict(d, sensor=sensor_dict(mi, "equirect", height, spp),
             integrator={"type": integrator, "max_depth": 8, "rr_depth": 1})
    scene = mi.load_dict(d)
    scene.sensors()[0].set_pose(T)
    return scene


def render(scene, seed: int, spp: int | None = None) -> np.ndarray:
    return np.asarray(mitsuba().render(scene, seed=seed, spp=spp or 0), dtype=np.float32)


def test_uniform_choice_is_mitsubas_path(apartment):
    _, d, T = apartment
    ours, theirs = load(d, T, "panosuncg_path"), load(d, T, "path")
    for seed in (1, 2):
        a, b = render(ours, seed), render(theirs, seed)
        assert a.mean() > 0.01
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)


def test_light_grid_is_a_distribution_favouring_the_local_light(apartment, mi):
    _, d, T = apartment
    sc = load(d, T, "panosuncg_path")
    g = light_grid(mi, sc, uniform_fraction=0.15)
    n = g["n"]
    assert n == len(sc.emitters()) == 4
    pmf, cdf = g["pmf"].reshape(-1, n), g["cdf"].reshape(-1, n)
    assert pmf.shape[0] == np.prod(g["dims"]) * 6  # a row per voxel and facing
    assert np.all(pmf >= 0.15 / n - 1e-6)
    np.testing.assert_allclose(pmf.sum(1), 1.0, atol=1e-5)
    np.testing.assert_array_equal(cdf[:, -1], 1.0)
    np.testing.assert_array_equal(light_grid(mi, sc)["pmf"], light_grid(mi, sc)["pmf"])  # deterministic
    coarse = light_grid(mi, sc, max_rays=20_000)  # many lights or a large scene: coarser voxels
    assert coarse["cell"] > g["cell"] and np.prod(coarse["dims"]) * 16 * 4 * n <= 20_000

    # Half a metre below each ceiling panel (flat emitters), facing up (+z, the 5th facing),
    # that panel is the likeliest choice.
    panels = 0
    for e, emitter in enumerate(sc.emitters()):
        b = emitter.get_shape().bbox()
        lo, hi = np.array(b.min), np.array(b.max)
        if hi[2] - lo[2] > 1e-3:
            continue  # a window view (vertical)
        panels += 1
        p = (lo + hi) / 2 - [0.0, 0.0, 0.5]
        i, j, k = np.floor((p - g["lo"]) / g["cell"]).astype(int)
        up, down = pmf[((k * g["dims"][1] + j) * g["dims"][0] + i) * 6 + np.array([4, 5])]
        assert int(np.argmax(up)) == e and up[e] > 0.5, up
        assert down[e] < 0.5 * up[e], down  # facing down, the light above counts for little
    assert panels == 2


def test_grid_keeps_the_mean_and_lowers_noise(apartment, mi):
    _, d, T = apartment
    ref_scene = load(d, T, "path", height=32, spp=64)
    ref = np.mean([render(ref_scene, 100 + k) for k in range(8)], axis=0)  # 512 spp
    uniform, grid = load(d, T, "panosuncg_path", height=32, spp=16), load(d, T, "panosuncg_path", height=32, spp=16)
    grid.integrator().set_light_grid(light_grid(mi, grid))
    imgs = {k: [render(s, seed) for seed in range(1, 5)] for k, s in (("uniform", uniform), ("grid", grid))}
    # Unbiased: the mean of 4 x 16 spp agrees with the 512-spp reference either way.
    for k in imgs:
        assert abs(np.mean(imgs[k]) / ref.mean() - 1) < 0.02, k
    srgb = linear_to_srgb8(ref).astype(np.float64)
    noise = {k: np.mean([np.sqrt(np.mean((linear_to_srgb8(i) - srgb) ** 2)) for i in v]) for k, v in imgs.items()}
    assert noise["grid"] < 0.8 * noise["uniform"], noise


def test_emitter_triangles_partition_each_emitter_by_area(apartment, mi):
    _, d, T = apartment
    sc = load(d, T, "panosuncg_path")
    t = emitter_triangles(mi, sc)
    emitters = sc.emitters()
    np.testing.assert_allclose(t["area"], [e.get_shape().surface_area()[0] for e in emitters], rtol=1e-5)
    for e in range(len(emitters)):
        lo, hi = t["cdf_lo"][t["emitter"] == e], t["cdf_hi"][t["emitter"] == e]
        assert lo[0] == 0 and hi[-1] == 1 and np.all(lo[1:] == hi[:-1]) and np.all(hi >= lo)
        area = 0.5 * np.linalg.norm(np.cross(t["e1"], t["e2"]), axis=1)[t["emitter"] == e]
        np.testing.assert_allclose(hi - lo, area / area.sum(), atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(t["n"], axis=1), 1.0, atol=1e-6)
    # A constant environment is no mesh: the integrator leaves emitter sampling to Mitsuba.
    assert emitter_triangles(mi, load(scenes.to_mitsuba(apartment[0], environment=True), T, "panosuncg_path")) is None


def test_triangle_table_samples_are_mitsubas(apartment, mi):
    """The table reproduces ``emitter.sample_direction`` sample for sample, so the image with
    it equals the image with Mitsuba's emitter calls (same grid, same seed)."""
    _, d, T = apartment
    import drjit as dr

    sc = load(d, T, "panosuncg_path")
    g = light_grid(mi, sc)
    sc.integrator().set_light_grid(g)
    n = 4096
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(7, n)
    b = sc.bbox()
    it = dr.zeros(mi.SurfaceInteraction3f, n)
    it.p = mi.Point3f(*[b.min[a] + (b.max[a] - b.min[a]) * sampler.next_1d() for a in range(3)])
    for e, emitter in enumerate(sc.emitters()):
        u = sampler.next_2d()
        ds_m, spec_m = emitter.sample_direction(it, u, True)
        ds_o, spec_o = sc.integrator()._sample_triangles(sc, it, mi.UInt32(e), u, True)
        np.testing.assert_allclose(np.array(ds_o.p), np.array(ds_m.p), atol=2e-5)
        faces = np.array(spec_m).max(0) > 0  # Mitsuba: zero radiance where the light faces away
        assert 0 < faces.sum() and np.array_equal(np.array(ds_o.pdf) > 0, faces)
        np.testing.assert_allclose(np.array(ds_o.pdf)[faces], np.array(ds_m.pdf)[faces], rtol=1e-4)
        np.testing.assert_allclose(np.array(spec_o)[:, faces], np.array(spec_m)[:, faces], rtol=2e-3)
        np.testing.assert_allclose(np.array(emitter.pdf_direction(it, ds_o, True))[faces],
                                   np.array(ds_o.pdf)[faces], rtol=1e-5)

    mitsubas = load(d, T, "panosuncg_path", height=32, spp=16)
    mitsubas.integrator().set_light_grid(dict(g, triangles=None))
    table = load(d, T, "panosuncg_path", height=32, spp=16)
    table.integrator().set_light_grid(g)
    a, b = render(table, 3), render(mitsubas, 3)
    assert a.mean() > 0.1
    np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-5)


def test_renderer_uses_the_grid_by_default(apartment):
    _, d, _ = apartment
    from panosuncg.render.renderer import FrameRenderer

    r = FrameRenderer(d, scenes.shape_labels(d), RenderSettings(height=8, denoise=False, modalities=("rgb",)))
    assert r.scene.integrator().grid["n"] == 4
    r = FrameRenderer(d, scenes.shape_labels(d), RenderSettings(height=8, denoise=False, modalities=("rgb",),
                                                                light_sampling="uniform"))
    assert str(r.scene.integrator()).startswith("PathIntegrator")


def test_light_sampling_setting_is_validated():
    with pytest.raises(PanosuncgError, match="light_sampling"):
        RenderSettings(light_sampling="nearest")
    from panosuncg.dataset.config import config_from_dict

    with pytest.raises(PanosuncgError, match=r"^render\.light_sampling: Input should be 'grid' or 'uniform'"):
        config_from_dict({"render": {"light_sampling": "nearest"}})
    assert config_from_dict({}).render == RenderSettings()
