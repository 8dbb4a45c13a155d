"""Rendering: sensor conventions (SPEC 1-3), geometry passes against an independent
Embree ray cast of the same mesh, cubemap vs equirect, kernel reuse, RGB, files."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh
from scipy.ndimage import maximum_filter
from scipy.spatial.transform import Rotation

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import linear_to_srgb8, read_depth_exr, read_exr, read_normal_exr, read_png
from panosuncg.geometry.cubemap import equi_to_cube_np, face_rays
from panosuncg.geometry.equirect import equirect_rays
from panosuncg.geometry.poses import level_camera_rotation
from panosuncg.render.renderer import (
    FrameRenderer,
    RenderSettings,
    faces_to_strip,
    strip_to_faces,
    write_frame,
)
from panosuncg.render.sensors import sensor_to_world

GEO = ("depth", "normal", "semantic", "instance")


def pose(R: np.ndarray, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def random_poses(n: int, seed: int) -> list[np.ndarray]:
    """Poses in free space of the box room, with arbitrary (tilted) orientations."""
    rng = np.random.default_rng(seed)
    rots = Rotation.random(n, random_state=seed).as_matrix()
    centres = [(2.5, 2.0, 1.5), (3.2, 1.6, 2.2), (1.0, 3.0, 1.0), (5.2, 1.8, 0.9)]
    return [pose(rots[i], np.array(centres[i % 4]) + rng.uniform(-0.2, 0.2, 3)) for i in range(n)]


def embree_cast(mesh: trimesh.Trimesh, T: np.ndarray, dirs_cam: np.ndarray):
    """Independent reference: Embree (via trimesh) ray cast. Returns range, tri index, world dirs."""
    d = dirs_cam.reshape(-1, 3) @ T[:3, :3].T
    o = np.broadcast_to(T[:3, 3], d.shape)
    caster = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    tri, ray, loc = caster.intersects_id(o, d, multiple_hits=False, return_locations=True)
    rng = np.zeros(len(d))
    face = np.full(len(d), -1)
    rng[ray] = np.linalg.norm(loc - o[ray], axis=1)
    face[ray] = tri
    return rng, face, d


def test_sensor_to_world_validates():
    with pytest.raises(PanosuncgError):
        sensor_to_world(np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(PanosuncgError):
        sensor_to_world(bad)
    T = pose(level_camera_rotation(0.3), [1, 2, 3])
    np.testing.assert_array_equal(sensor_to_world(T), T)


def test_level_camera_axes_follow_spec(box_room_scene):
    """Level camera at (3, 2, 1.4) looking along world +x in a 6 x 4 x 2.8 m room:
    image centre sees the x = 6 wall, the right quarter (camera +x = world -y) the y = 0
    wall, the left quarter the y = 4 wall, the top row the ceiling, the bottom the floor."""
    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=64, modalities=GEO))
    R = level_camera_rotation(0.0)
    np.testing.assert_allclose(R, np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]]), atol=1e-12)
    # Move the camera so that no box is on these lines of sight.
    geo = r.geometry(pose(R, [3.0, 2.0, 1.4]))
    depth, H, W = geo["depth"], 64, 128
    c = np.cos(np.pi / H / 2)  # pixel centres sit half a pixel off the exact axes
    assert depth[H // 2, W // 2] == pytest.approx(3.0 / c, rel=2e-3)  # forward: wall x = 6
    assert depth[H // 2, 3 * W // 4] == pytest.approx(2.0 / c, rel=2e-3)  # right: wall y = 0
    assert depth[H // 2, W // 4] == pytest.approx(2.0 / c, rel=2e-3)  # left: wall y = 4
    assert geo["semantic"][0].min() >= 3 and geo["semantic"][-1].max() == 1  # ceiling/lamp up, floor down
    assert depth[-1].mean() == pytest.approx(1.4, rel=2e-3)
    # Normals in the camera frame face the camera: floor normal points up = camera -y.
    np.testing.assert_allclose(geo["normal"][-1, W // 2], [0, -1, 0], atol=1e-5)
    np.testing.assert_allclose(geo["normal"][H // 2, W // 2], [0, 0, -1], atol=1e-5)


@pytest.mark.parametrize("camera", ["equirect", "cubemap"])
def test_pixel_centre_rays_match_spec(box_room_scene, camera, mi):
    """The plugin's directions at pixel centres equal the geometry module's SPEC rays."""
    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=32, camera=camera, modalities=GEO))
    got = np.asarray(r.sensor.local_directions(r._pixel_centres)).T
    fh, fw = r.settings.film_size
    got = got.reshape(fh, fw, 3)
    if camera == "equirect":
        ref = equirect_rays(32, dtype=torch.float64).numpy()
    else:
        got = strip_to_faces(got)
        ref = face_rays(16, dtype=torch.float64).numpy()
    np.testing.assert_allclose(got, ref, atol=2e-6)
    # Jittered film samples: any position maps by the same formula (sub-pixel jitter).
    if camera == "equirect":
        p = np.random.default_rng(0).random((2, 1000)).astype(np.float32)
        ray, _ = r.sensor.sample_ray(0.0, 0.5, mi.Point2f(p[0], p[1]), mi.Point2f(0.5, 0.5))
        lon, lat = 2 * np.pi * p[0] - np.pi, np.pi * p[1] - np.pi / 2
        ref = np.stack([np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)])
        np.testing.assert_allclose(np.asarray(ray.d), ref, atol=2e-6)


def test_geometry_passes_match_embree(box_room_scene):
    """Depth within 1 mm on >= 99.9 % of pixels, normals within 1 degree, labels = hit triangle's."""
    d, labels, mesh = box_room_scene
    H = 64
    r = FrameRenderer(d, labels, RenderSettings(height=H, modalities=GEO))
    dirs = equirect_rays(H, dtype=torch.float64).numpy()
    face_normals = mesh.face_normals
    for T in random_poses(3, seed=1):
        geo = r.geometry(T)
        ref, face, dw = embree_cast(mesh, T, dirs)
        hit = face >= 0
        assert hit.mean() > 0.999  # a closed room
        depth = geo["depth"].reshape(-1)
        assert np.mean(np.abs(depth - ref) < 1e-3) >= 0.999
        n_ref = face_normals[face[hit]]
        n_ref = np.where((np.sum(n_ref * dw[hit], 1) > 0)[:, None], -n_ref, n_ref) @ T[:3, :3]  # world -> camera
        n = geo["normal"].reshape(-1, 3)[hit]
        ang = np.degrees(np.arccos(np.clip(np.sum(n * n_ref, 1), -1, 1)))
        assert np.mean(ang < 1.0) >= 0.999
        for key in ("semantic", "instance"):
            lab = mesh.face_attributes[key][face[hit]]
            assert np.mean(geo[key].reshape(-1)[hit] == lab) >= 0.999


def test_cubemap_matches_converted_equirect(box_room_scene):
    """A native cubemap render agrees with equi_to_cube of an equirect render (depth within 1 %
    away from depth edges), and labels agree the same way."""
    d, labels, _ = box_room_scene
    T = random_poses(1, seed=7)[0]
    equi = FrameRenderer(d, labels, RenderSettings(height=256, modalities=GEO)).geometry(T)
    cube = FrameRenderer(d, labels, RenderSettings(height=96, camera="cubemap", modalities=GEO)).geometry(T)
    w = 48
    conv = equi_to_cube_np(equi["depth"], w, mode="nearest")
    native = cube["depth"]
    assert native.shape == conv.shape == (6, w, w)
    # Edges: instance boundaries and depth jumps between neighbours, widened by a pixel.
    inst = cube["instance"].astype(np.int64)
    edge = np.zeros_like(native, dtype=bool)
    for axis in (1, 2):
        jump = (np.diff(inst, axis=axis) != 0) | (np.abs(np.diff(np.log(native), axis=axis)) > 0.05)
        pad = [(0, 0)] * 3
        pad[axis] = (0, 1)
        edge |= np.pad(jump, pad)
        pad[axis] = (1, 0)
        edge |= np.pad(jump, pad)
    smooth = ~np.stack([maximum_filter(f, size=3) for f in edge])
    assert smooth.mean() > 0.6
    rel = np.abs(conv - native) / native
    assert np.mean(rel[smooth] < 0.01) >= 0.99
    sem = equi_to_cube_np(equi["semantic"].astype(np.float32), w, mode="nearest")
    assert np.mean(sem[smooth] == cube["semantic"][smooth]) >= 0.99


@pytest.mark.parametrize("freeze", [True, False])
def test_frames_after_the_first_reuse_kernels(box_room_scene, freeze):
    """Later frames neither recompile (kernel cache hits) nor, when frozen, re-trace."""
    import drjit as dr

    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=32, spp=4), freeze=freeze)
    poses = random_poses(6, seed=3)
    for i in range(3):
        r.render(poses[i], seed=i)
    traced = r.recordings
    frames = [r.render(T, seed=i) for i, T in enumerate(poses[3:5], 3)]
    assert r.recordings == traced  # no re-tracing (frozen) once warm
    if freeze:
        assert all(n is not None and n >= 1 for n in traced.values())
    assert not np.array_equal(frames[0]["depth"], frames[1]["depth"])  # the pose did change
    # Toggling a JIT flag may re-trace once, but every kernel must come from the cache.
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        r.render(poses[5], seed=5)
        jit = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert all(k["cache_hit"] for k in jit)
    assert jit or freeze


def test_rgb_denoised_is_closer_to_reference_and_deterministic(box_room_scene):
    d, labels, _ = box_room_scene
    T = pose(level_camera_rotation(0.4), [2.5, 2.0, 1.5])
    ref = FrameRenderer(d, labels, RenderSettings(height=32, spp=256, denoise=False, modalities=("rgb",))).rgb(T, 1)
    noisy = FrameRenderer(d, labels, RenderSettings(height=32, spp=4, denoise=False, modalities=("rgb",))).rgb(T, 2)
    den_r = FrameRenderer(d, labels, RenderSettings(height=32, spp=4, modalities=("rgb",)))
    den = den_r.rgb(T, 2)
    assert ref.shape == den.shape == (32, 64, 3) and np.isfinite(den).all() and den.min() >= 0
    assert ref.mean() > 0.05  # the lamp lights the room
    # Compare what is stored: 8-bit sRGB (the lamp's HDR values are clipped there).
    err = lambda a: np.abs(linear_to_srgb8(a).astype(float) - linear_to_srgb8(ref)).mean()  # noqa: E731
    assert err(den) < 0.7 * err(noisy)
    np.testing.assert_array_equal(den_r.rgb(T, 2), den)  # same seed, same image (llvm)


def test_guides_average_the_first_hits_at_the_fixed_sub_pixel_positions(box_room_scene):
    """Albedo guides = mean reflectance of the triangles an independent Embree cast hits at
    each of the guide offsets; the normal is that triangle's where all the rays of a pixel
    hit the same one; no randomness (two calls agree bit for bit)."""
    from panosuncg.geometry.equirect import angles_to_rays, pixels_to_angles
    from panosuncg.testing import box_room

    d, labels, twin = box_room_scene
    parts, _ = box_room()
    colour = np.concatenate([np.tile(col, (len(m.faces), 1)) for m, col, _ in parts.values()])
    lamp = np.concatenate([np.full(len(m.faces), e is not None) for m, _, e in parts.values()])
    offsets = ((0.1, 0.3), (0.6, 0.9), (0.85, 0.05))
    r = FrameRenderer(d, labels, RenderSettings(height=32), guide_offsets=offsets)
    T = random_poses(1, seed=5)[0]
    albedo, normal = r.guides(T)
    assert albedo.shape == normal.shape == (32, 64, 3)
    v, u = np.mgrid[0:32, 0:64].astype(np.float64)
    expect, faces = 0.0, []
    for ox, oy in offsets:
        lon, lat = pixels_to_angles(torch.from_numpy(u + ox - 0.5), torch.from_numpy(v + oy - 0.5), 32)
        _, face, _ = embree_cast(twin, T, angles_to_rays(lon, lat).numpy())
        assert (face >= 0).all()
        expect = expect + colour[face].reshape(32, 64, 3) / len(offsets)
        faces.append(face.reshape(32, 64))
    ok = ~np.any([lamp[f] for f in faces], axis=0)  # Mitsuba's lamp is a rectangle of its own BSDF
    assert ok.mean() > 0.9
    np.testing.assert_allclose(albedo[ok], expect[ok], atol=2e-3)
    # Where every ray hits the same triangle the normal is that triangle's (flat walls, boxes).
    one = ok & (faces[0] == faces[1]) & (faces[1] == faces[2])
    assert one.mean() > 0.5
    np.testing.assert_allclose(normal[one], twin.face_normals[faces[0][one]], atol=1e-4)
    a2, n2 = r.guides(T)
    np.testing.assert_array_equal(a2, albedo)
    np.testing.assert_array_equal(n2, normal)
    with pytest.raises(PanosuncgError, match="guide_offsets"):
        FrameRenderer(d, labels, RenderSettings(height=8), guide_offsets=((0.5, 1.0),))


@pytest.mark.parametrize("camera", ["equirect", "cubemap"])
def test_write_frame_layout_and_dtypes(box_room_scene, tmp_path, camera):
    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=32, camera=camera, spp=2, rgb_exr=True))
    frame = r.render(random_poses(1, seed=5)[0], seed=0)
    paths = write_frame(tmp_path, 3, frame, cubemap=camera == "cubemap")
    assert paths["rgb"] == "rgb/000003.png" and paths["depth"] == "depth/000003.exr"
    shape = (32, 64) if camera == "equirect" else (16, 96)
    rgb = read_png(tmp_path / paths["rgb"])
    assert rgb.shape == (*shape, 3) and rgb.dtype == np.uint8
    depth = read_depth_exr(tmp_path / paths["depth"])
    lay = faces_to_strip if camera == "cubemap" else (lambda a: a)
    np.testing.assert_array_equal(depth, lay(frame["depth"]))
    np.testing.assert_array_equal(read_normal_exr(tmp_path / paths["normal"]), lay(frame["normal"]))
    for key in ("semantic", "instance"):
        lab = read_png(tmp_path / paths[key])
        assert lab.dtype == np.uint16
        np.testing.assert_array_equal(lab, lay(frame[key]))
    np.testing.assert_array_equal(rgb, lay(frame["rgb"]))
    lin = read_exr(tmp_path / "rgb_linear/000003.exr")
    np.testing.assert_array_equal(np.stack([lin[c] for c in "RGB"], -1), lay(frame["rgb_linear"]))
    assert np.abs(frame["rgb"].astype(int) - linear_to_srgb8(frame["rgb_linear"])).max() <= 1
    assert not list(tmp_path.rglob(".*"))  # no temporary files left


def test_srgb8_kernel_follows_the_srgb_curve(box_room_scene):
    """The renderer's Dr.Jit sRGB encoder agrees with the numpy reference (float32 pow
    implementations may differ by one level exactly at a rounding boundary)."""
    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=16, spp=1, denoise=False, modalities=("rgb",)))
    x = np.concatenate([np.linspace(-0.5, 1.5, 3000), np.geomspace(1e-7, 1.0, 3000)]).astype(np.float32)
    for a in (x.reshape(-1, 4, 3), x[::-1].reshape(-1, 2, 3)):
        got, ref = r.srgb8(a), linear_to_srgb8(a)
        assert got.dtype == np.uint8 and got.shape == a.shape
        assert np.abs(got.astype(int) - ref).max() <= 1 and (got != ref).mean() < 1e-3
    assert r.srgb8(np.array([[[-1.0, 0.0, 2.0]]], np.float32)).tolist() == [[[0, 0, 255]]]


def test_srgb8_records_once_whatever_the_input_alignment(box_room_scene):
    """numpy decides where an image's memory starts; Dr.Jit records a frozen kernel apart for
    aligned and unaligned inputs, so the renderer aligns them (else a second recording
    happened at a random frame)."""
    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=8, spp=1, denoise=False, modalities=("rgb",)), freeze=True)
    img = np.random.default_rng(0).random((8, 16, 3), dtype=np.float32)
    buf = np.empty(img.size + 64, np.float32)
    ref = r.srgb8(img)
    for start in range(16):  # every 4-byte offset within 64 bytes
        view = buf[start:start + img.size].reshape(img.shape)
        view[...] = img
        assert np.array_equal(r.srgb8(view), ref)
    assert r.recordings["srgb8"] == 1


def test_settings_validation():
    with pytest.raises(PanosuncgError):
        RenderSettings(height=33)
    with pytest.raises(PanosuncgError):
        RenderSettings(camera="fisheye")
    with pytest.raises(PanosuncgError):
        RenderSettings(modalities=("rgb", "albedo"))


def test_denoiser_reused_across_frames_and_sizes_matches_a_fresh_one():
    from panosuncg.render.renderer import Denoiser

    rng = np.random.default_rng(0)
    frames = [tuple(rng.random(shape, dtype=np.float32) for _ in range(3)) for shape in ((32, 64, 3), (32, 64, 3), (16, 32, 3))]
    reused = Denoiser("fast")
    outs = [reused(*f) for f in frames]
    for (color, albedo, normal), out in zip(frames, outs, strict=True):  # earlier results are not overwritten
        assert out.shape == color.shape and np.isfinite(out).all()
        assert np.abs(out - color).mean() > 1e-3  # it did denoise
        np.testing.assert_array_equal(out, Denoiser("fast")(color, albedo, normal))


def test_russian_roulette_setting_reaches_the_path_tracer_and_is_unbiased(box_room_scene):
    d, labels, _ = box_room_scene
    T = pose(level_camera_rotation(0.4), [2.5, 2.0, 1.5])

    def rgb(rr: int) -> np.ndarray:
        s = RenderSettings(height=32, spp=512, max_depth=6, rr_depth=rr, denoise=False, modalities=("rgb",))
        return FrameRenderer(d, labels, s).rgb(T, 3)

    full, roulette = rgb(6), rgb(1)
    assert not np.array_equal(full, roulette)  # paths were cut early: the setting is applied
    assert abs(roulette.mean() / full.mean() - 1) < 0.03  # ...without darkening the image
    with pytest.raises(PanosuncgError):
        RenderSettings(rr_depth=0)


class _FailsAt:
    """A FrameRenderer stand-in whose ``trace`` raises at frame ``bad``."""

    def __init__(self, renderer, bad: int):
        self.renderer, self.bad, self.settings = renderer, bad, renderer.settings
        self.denoise, self.finish = renderer.denoise, renderer.finish

    def trace(self, T, seed):
        if seed == self.bad:
            raise RuntimeError("boom")
        return self.renderer.trace(T, seed)


def test_render_frames_writes_in_order_and_keeps_finished_frames(box_room_scene, tmp_path, monkeypatch):
    import panosuncg.render.trajectory as traj
    from panosuncg.fileio import sha256_file

    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=16, spp=1, denoise=False))
    poses = np.stack(random_poses(4, seed=2))
    seen: list[int] = []
    hashes = traj.render_frames(r, poses, tmp_path / "ok", range(4), 0, on_frame=seen.append)
    assert seen == [0, 1, 2, 3]
    assert len(hashes) == 4 * 5 and all(sha256_file(tmp_path / "ok" / k) == v for k, v in hashes.items())

    monkeypatch.setattr(traj, "frame_seed", lambda base, i: i)
    seen.clear()
    with pytest.raises(RuntimeError, match="boom"):
        traj.render_frames(_FailsAt(r, 2), poses, tmp_path / "bad", range(4), 0, on_frame=seen.append)
    assert seen == [0, 1]  # frame 1 was still being denoised when frame 2 failed...
    assert traj.frames_done(tmp_path / "bad", 1, r.settings.modalities)  # ...and it was finished
    assert not traj.frames_done(tmp_path / "bad", 2, r.settings.modalities)
    assert not list((tmp_path / "bad").rglob(".*"))  # no temporary files left


@pytest.mark.parametrize("camera", ["equirect", "cubemap"])
def test_pipelined_frames_equal_frames_rendered_one_at_a_time(box_room_scene, tmp_path, camera):
    """render_frames denoises on another thread while the next frame traces; the files are
    the same bytes as rendering, denoising and writing each frame in turn."""
    import panosuncg.render.trajectory as traj
    from panosuncg.fileio import sha256_file
    from panosuncg.render.renderer import write_frame

    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=32, spp=2, rgb_exr=True, camera=camera))
    assert r.denoiser is not None
    poses = np.stack(random_poses(3, seed=6))
    hashes = traj.render_frames(r, poses, tmp_path / "pipe", range(3), 9)
    for i, T in enumerate(poses):
        frame = r.render(T, traj.frame_seed(9, i))
        for rel in write_frame(tmp_path / "seq", i, frame, cubemap=camera == "cubemap").values():
            assert sha256_file(tmp_path / "seq" / rel) == hashes[rel], rel
    assert len(hashes) == 3 * 6


def test_garbage_collection_is_paused_while_kernels_are_traced(box_room_scene, monkeypatch):
    """A collection that frees a dropped renderer while Dr.Jit records a frozen kernel aborts
    the process ("enqueue_host_func(): this function cannot be recorded"), so the kernels
    run with the cyclic collector paused, and it is back on afterwards."""
    import gc

    from panosuncg.render import plugins

    d, labels, _ = box_room_scene
    cls = plugins.PanoSensor
    seen: list[bool] = []
    orig = cls.local_directions
    monkeypatch.setattr(cls, "local_directions", lambda self, p: (seen.append(gc.isenabled()), orig(self, p))[1])
    r = FrameRenderer(d, labels, RenderSettings(height=16, spp=2))
    assert gc.isenabled()
    r.render(random_poses(1, seed=4)[0], seed=0)
    assert seen and not any(seen)  # traced (geometry and RGB) with the collector off
    assert gc.isenabled()


def _owns_its_memory(a: np.ndarray) -> bool:
    while isinstance(a, np.ndarray) and a.base is not None:
        a = a.base
    return isinstance(a, np.ndarray) or isinstance(a, bytes)


@pytest.mark.parametrize("camera", ["equirect", "cubemap"])
def test_frames_hold_no_drjit_memory(box_room_scene, camera):
    """Every array a frame hands to the denoiser and writer threads owns its memory: a numpy
    view of a Dr.Jit array freed on the writer thread deadlocked builds against a frozen
    kernel on the render thread (both threads waiting for the lock the other holds)."""
    d, labels, _ = box_room_scene
    r = FrameRenderer(d, labels, RenderSettings(height=16, spp=2, camera=camera, rgb_exr=True))
    T = random_poses(1, seed=5)[0]
    traced = r.trace(T, seed=1)
    arrays = {**traced.passes, "color": traced.color, "albedo": traced.guides[0], "guide_normal": traced.guides[1]}
    arrays.update({f"out_{k}": v for k, v in r.finish(traced, r.denoise(traced)).items()})
    assert {"depth", "normal", "semantic", "color", "out_rgb"} <= set(arrays)
    bad = [k for k, a in arrays.items() if not _owns_its_memory(a)]
    assert not bad, f"views of Dr.Jit memory: {bad}"


def test_textured_emitters_light_the_scene_without_bias(monkeypatch, mi):
    """Light sampled from the textured window views (emitter sampling) equals the estimate
    that never samples emitters (BSDF sampling only). Mitsuba's own UV-space sampling of
    a bitmap emitter came out 1.2 % dark here; the area-sampled radiance is within 0.2 %."""
    from panosuncg.scenes import generate_scene, load_preset, shape_labels, to_mitsuba
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = generate_scene(0, load_preset("tiny"))
    assert any(o.emission is not None and scene.materials[o.material].texture is not None for o in scene.objects)
    T = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=4, min_frames=2))[0].T_wc[1]

    def mean_rgb(bsdf_only: bool) -> float:
        with monkeypatch.context() as m:
            if bsdf_only:  # emitters are never picked for next-event estimation...
                load = mi.load_dict
                m.setattr(mi, "load_dict", lambda dct, *a, **k: load(
                    {**dct, "sampling_weight": 0.0} if isinstance(dct, dict) and dct.get("type") == "area" else dct, *a, **k))
            d = to_mitsuba(scene)
        if bsdf_only:  # ...only this black environment is (so the emitter pmf is defined)
            d["no_light"] = {"type": "constant", "radiance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}}
        else:
            assert any("AreaSampledTexture" in str(e) for e in mi.load_dict(d).emitters())
        s = RenderSettings(height=16, spp=4096, max_depth=2, denoise=False, modalities=("rgb",))
        r = FrameRenderer(d, shape_labels(d), s, freeze=False)
        return float(np.mean([r.rgb(T, seed).mean() for seed in (1, 2)]))

    assert abs(mean_rgb(False) / mean_rgb(True) - 1) < 0.006


def test_rgb_kernel_of_a_textured_scene_is_recorded_once():
    """Textured BSDFs and textured emitters: the RGB kernel runs frozen (not re-traced)."""
    from panosuncg.scenes import generate_scene, load_preset, shape_labels, to_mitsuba
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = generate_scene(0, load_preset("tiny"))
    poses = plan_trajectories(scene, 1, 0, TrajectoryConfig(frames=6, min_frames=5))[0].T_wc
    d = to_mitsuba(scene)
    r = FrameRenderer(d, shape_labels(d), RenderSettings(height=16, spp=2), freeze=True)
    counts = []
    for i, T in enumerate(poses[:5]):
        r.render(T, i)
        counts.append(r.recordings["rgb"])
    assert counts[-1] is not None and counts[-1] == counts[-3]  # replayed, no new recordings


def test_a_frame_does_not_depend_on_the_frames_rendered_before_it():
    """A build renders a trajectory's frames one after another with one renderer; each must
    equal the same frame rendered by a fresh renderer. Under ``dr.freeze`` (the default
    until 2026-12-24) this home's radiance went wrong from the third frame on, by up to
    +60 % in the image mean, and builds with different worker counts differed."""
    from panosuncg.render.renderer import frame_seed
    from panosuncg.scenes import generate_scene, load_preset, shape_labels, to_mitsuba
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = generate_scene(1001, load_preset("apartment"))
    poses = plan_trajectories(scene, 1, 1001, TrajectoryConfig(frames=24))[0].T_wc
    d = to_mitsuba(scene)
    s = RenderSettings(height=64, spp=8, max_depth=4, rr_depth=5, modalities=("rgb", "depth"))
    r = FrameRenderer(d, shape_labels(d), s)
    seq = [r.trace(poses[i], frame_seed(7, i)).color for i in range(8)]
    for i in (2, 5, 7):
        fresh = FrameRenderer(d, shape_labels(d), s).trace(poses[i], frame_seed(7, i)).color
        np.testing.assert_array_equal(seq[i], fresh, err_msg=f"frame {i}")


def test_denoising_does_not_import_torch():
    """pyoidn would import torch (~2 s per render process); the renderer hides it, and
    torch still imports normally afterwards."""
    import subprocess
    import sys

    code = ("import sys, numpy as np; from panosuncg.render.renderer import Denoiser; "
            "x = np.random.default_rng(0).random((8, 16, 3), dtype=np.float32); "
            "y = Denoiser()(x, x, 2 * x - 1); assert y.shape == x.shape and np.isfinite(y).all(); "
            "assert 'torch' not in sys.modules, 'torch was imported'; "
            "import torch; assert torch.zeros(2).sum().item() == 0")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_plugins_document_their_parameters_and_register_for_one_variant(mi, monkeypatch):
    """Each plugin's docstring lists every scene-dict parameter its constructor reads;
    ``register`` is idempotent, loads by name, and refuses a variant switch."""
    import inspect
    import re

    from panosuncg.render import plugins
    from panosuncg.scenes import plugins as scene_plugins

    for cls in (plugins.PanoSensor, plugins.PanoPath, scene_plugins.AreaSampledTexture):
        read = set(re.findall(r'props(?:\.get\(|\[)"(\w+)"', inspect.getsource(cls.__init__)))
        block = cls.__doc__.split("Scene-dict parameters:")[1]
        assert read and all(re.search(rf"^\s+{p} \(", block, re.M) for p in read), (cls, read)
    plugins.register(mi)
    plugins.register(mi)
    integrator = mi.load_dict({"type": "panosuncg_path", "max_depth": 3, "rr_depth": 2})
    assert isinstance(integrator, plugins.PanoPath) and (integrator.max_depth, integrator.rr_depth) == (3, 2)
    monkeypatch.setattr(plugins, "VARIANT", "scalar_rgb")
    with pytest.raises(PanosuncgError, match="one variant per process"):
        plugins.register(mi)
