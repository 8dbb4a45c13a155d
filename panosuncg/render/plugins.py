"""panosuncg's Mitsuba 3 plugins for rendering: the ``panosuncg_pano`` sensor and the
``panosuncg_path`` integrator, as module-level classes (Mitsuba's own Python plugins'
pattern, ``mitsuba/python/ad/integrators``).

The classes subclass the Mitsuba classes of the variant active when this module is first
imported, so import it only once a variant is chosen (importing it chooses the default,
:func:`panosuncg._mitsuba.active`), then call :func:`register`; one variant per process
(docs/design/plugins.md). The algorithms the plugins run, and their helpers that need no
variant at import, are in :mod:`panosuncg.render.sensors` and
:mod:`panosuncg.render.integrator`.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from panosuncg._mitsuba import active, require_variant
from panosuncg.errors import PanosuncgError
from panosuncg.render import integrator, sensors
from panosuncg.render.surfaces import intersect

mi = active()
import drjit as dr  # noqa: E402 - after the variant (and its libLLVM) is chosen

VARIANT: str = mi.variant()
__all__ = ["VARIANT", "PanoPath", "PanoSensor", "register"]


class PanoSensor(mi.Sensor):
    """Panoramic camera ``panosuncg_pano`` (:mod:`panosuncg.render.sensors`): its local
    frame is the OpenCV camera frame (SPEC section 1); film position ``p`` in [0, 1)^2 maps
    to a direction by the SPEC formulas, pixel (u, v) covering ``[u/W, (u+1)/W)``.

    Scene-dict parameters:
        mode (str, default ``"equirect"``): ``"equirect"`` (film 2H x H, SPEC section 2) or
            ``"cubemap"`` (film 6w x w, faces side by side in the paper's order back, down,
            front, left, right, up; SPEC section 3).
        to_world (transform, default identity): camera-to-world pose ``T_wc`` (a rigid
            transform, metres); later poses go through :meth:`set_pose`.
        film, sampler: as for any Mitsuba sensor (:func:`~panosuncg.render.sensors.sensor_dict`
            gives an RGB ``hdrfilm`` with a box filter and an ``independent`` sampler).

    The pose lives in opaque Dr.Jit variables, so moving the camera reuses compiled kernels.
    """

    def __init__(self, props):
        super().__init__(props)
        self.mode = props.get("mode", "equirect")
        if self.mode not in sensors.MODES:
            raise PanosuncgError(f"sensor mode must be one of {sensors.MODES}, got {self.mode!r}")
        if self.mode == "cubemap":
            rot = sensors.face_rotations()  # [6, 3, 3] row-major
            self.face_rot = mi.Float(rot.reshape(-1).astype(np.float32))
        self.set_pose(np.array(props.get("to_world", mi.ScalarTransform4f()).matrix, dtype=np.float64))

    def set_pose(self, T_wc: np.ndarray) -> None:
        """Move the camera to ``T_wc`` [4, 4] (camera-to-world) without recompiling."""
        M = sensors.sensor_to_world(T_wc).astype(np.float32)
        self.origin = mi.Point3f(*[float(x) for x in M[:3, 3]])
        self.rot = mi.Matrix3f(M[:3, :3])
        dr.make_opaque(self.origin, self.rot)

    def local_directions(self, p):
        """Unit camera-frame directions for film positions ``p`` (mi.Point2f in [0,1)^2)."""
        if self.mode == "equirect":
            lon = 2.0 * dr.pi * p.x - dr.pi
            lat = dr.pi * p.y - 0.5 * dr.pi
            c = dr.cos(lat)
            return mi.Vector3f(c * dr.sin(lon), dr.sin(lat), c * dr.cos(lon))
        fx = p.x * 6.0
        face = mi.UInt32(dr.clip(dr.floor(fx), 0.0, 5.0))
        a = 2.0 * (fx - mi.Float(face)) - 1.0  # face-right, [-1, 1)
        b = 2.0 * p.y - 1.0  # face-down
        base = face * 9
        col = [dr.gather(mi.Float, self.face_rot, base + k) for k in range(9)]
        d = mi.Vector3f(
            col[0] * a + col[1] * b + col[2],
            col[3] * a + col[4] * b + col[5],
            col[6] * a + col[7] * b + col[8],
        )
        return dr.normalize(d)

    def world_rays(self, p, time=0.0, wavelengths=None):
        d_local = self.local_directions(p)
        d = dr.normalize(self.rot @ d_local)
        if wavelengths is None:
            return mi.Ray3f(self.origin, d)
        return mi.Ray3f(self.origin, d, time, wavelengths)

    def sample_ray(self, time, wavelength_sample, position_sample, aperture_sample, active=True):
        wavelengths, weight = self.sample_wavelengths(
            dr.zeros(mi.SurfaceInteraction3f), wavelength_sample, active
        )
        return self.world_rays(position_sample, time, wavelengths), weight

    def sample_ray_differential(self, time, wavelength_sample, position_sample, aperture_sample, active=True):
        ray, weight = self.sample_ray(time, wavelength_sample, position_sample, aperture_sample, active)
        return mi.RayDifferential3f(ray), weight

    def bbox(self):
        return mi.ScalarBoundingBox3f()

    def traverse(self, callback):
        super().traverse(callback)

    def to_string(self):
        return f"PanoSensor[mode={self.mode}]"


class PanoPath(mi.SamplingIntegrator):
    """Mitsuba's ``path`` estimator with per-voxel emitter selection, ``panosuncg_path``
    (:mod:`panosuncg.render.integrator`; unbiased, only its variance differs from ``path``).

    Scene-dict parameters:
        max_depth (int, default 8): longest path in segments (1: only emitters seen
            directly, 2: direct light), as Mitsuba's ``path``.
        rr_depth (int, default 1): segment from which Russian roulette may end a path.

    Then, from Python: :meth:`set_light_grid` with :func:`~panosuncg.render.integrator.light_grid`
    of the scene (without one, emitters are chosen uniformly, exactly as Mitsuba's ``path``
    does), and :meth:`set_surfaces` to fill surface interactions from the scene's triangle
    table (:mod:`panosuncg.render.surfaces`; same records, no per-shape virtual call).
    """

    def __init__(self, props):
        super().__init__(props)
        self.max_depth = int(props.get("max_depth", 8))
        self.rr_depth = int(props.get("rr_depth", 1))
        self.grid, self._tri, self._surfaces, self._sun = None, None, None, None

    @staticmethod
    def _mis(a, b):
        """Power-heuristic MIS weight of the strategy with pdf ``a`` against ``b``."""
        a2, b2 = a * a, b * b
        w = a2 / (a2 + b2)
        return dr.detach(dr.select(dr.isfinite(w), w, 0.0))

    def set_light_grid(self, grid: dict | None) -> None:
        """Choose emitters by :func:`~panosuncg.render.integrator.light_grid`'s ``grid`` (None: uniformly)."""
        self.grid, self._tri, self._sun = grid, None, None
        if grid is not None and grid.get("sun") is not None:
            sun = grid["sun"]
            self._sun = (mi.ScalarVector3f(*sun["direction"]), mi.ScalarColor3f(*sun["irradiance"]))
            self._portals = mi.UInt32(np.asarray(sun["portals"], dtype=np.uint32))
        if grid is not None:
            self._pmf, self._cdf = mi.Float(grid["pmf"]), mi.Float(grid["cdf"])
            self._index = mi.UInt32(grid["index"].astype(np.uint32))
            if grid.get("triangles") is not None:
                self._tri = {k: mi.UInt32(v) if v.dtype == np.uint32 else mi.Float(v.ravel())
                             for k, v in grid["triangles"].items()}

    def set_surfaces(self, surfaces: dict | None) -> None:
        """Use :func:`panosuncg.render.surfaces.to_device` arrays (None: Mitsuba's own)."""
        self._surfaces = surfaces

    def _row(self, p, n):
        """First pmf/cdf entry of the row for points ``p`` facing ``n`` (mi.Point3f, mi.Vector3f)."""
        g = self.grid
        q = (p - mi.ScalarPoint3f(*g["lo"])) * (1.0 / g["cell"])
        nx, ny, nz = g["dims"]
        i = mi.UInt32(dr.clip(mi.Int32(dr.floor(q.x)), 0, nx - 1))
        j = mi.UInt32(dr.clip(mi.Int32(dr.floor(q.y)), 0, ny - 1))
        k = mi.UInt32(dr.clip(mi.Int32(dr.floor(q.z)), 0, nz - 1))
        a = dr.abs(n)
        facing = dr.select((a.x >= a.y) & (a.x >= a.z), mi.UInt32(dr.select(n.x < 0, 1, 0)),
                           dr.select(a.y >= a.z, mi.UInt32(dr.select(n.y < 0, 3, 2)), mi.UInt32(dr.select(n.z < 0, 5, 4))))
        return (((k * ny + j) * nx + i) * 6 + facing) * g["n"]

    def _sample_emitter_direction(self, scene, si, n_front, sample, active):
        """``scene.sample_emitter_direction(si, sample, True, active)`` with the grid's
        choice for the point's voxel and the facing of ``n_front`` (its normal on the
        side the ray came from)."""
        if self.grid is None:
            return scene.sample_emitter_direction(si, sample, True, active)
        n = self.grid["n"]
        row = self._row(si.p, n_front)
        e = dr.binary_search(0, n - 1, lambda i: dr.gather(mi.Float, self._cdf, row + i, active) <= sample.x)
        e = dr.minimum(e, n - 1)
        pmf = dr.gather(mi.Float, self._pmf, row + e, active)
        below = dr.select(e > 0, dr.gather(mi.Float, self._cdf, row + e - 1, active & (e > 0)), 0.0)
        sample = mi.Point2f(dr.clip((sample.x - below) / pmf, 0.0, dr.one_minus_epsilon(mi.Float)), sample.y)
        if self._sun is None:
            is_sun, area = mi.Bool(False), active
        else:  # the sun is light n - 1; the scene's emitters are 0 .. n - 2
            is_sun = active & (e == n - 1)
            area = active & ~is_sun
            e = dr.minimum(e, n - 2)
        if self._tri is None:
            emitter = dr.gather(mi.EmitterPtr, scene.emitters_dr(), e, area)
            ds, spec = emitter.sample_direction(si, sample, area)
        else:
            ds, spec = self._sample_triangles(scene, si, e, sample, area)
        if self._sun is not None:  # a delta light: direction d, probability pmf, irradiance
            d, irradiance = mi.Vector3f(self._sun[0]), mi.Spectrum(self._sun[1])
            ds.d = dr.select(is_sun, d, ds.d)
            ds.p = dr.select(is_sun, si.p + d * 1e6, ds.p)
            ds.dist = dr.select(is_sun, 1e6, ds.dist)
            ds.pdf = dr.select(is_sun, 1.0, ds.pdf)
            ds.delta = ds.delta | is_sun
            spec = dr.select(is_sun, irradiance, spec)
        active &= ds.pdf != 0.0
        ds.pdf *= pmf
        spec *= dr.rcp(pmf)
        occluded = scene.ray_test(si.spawn_ray_to(ds.p), active & ~is_sun)
        if self._sun is not None:
            occluded |= is_sun & ~integrator.sun_visible(mi, scene, self._portals, si.spawn_ray(ds.d), active & is_sun)
        return ds, dr.select(active & ~occluded, spec, 0.0)

    def _sample_triangles(self, scene, it, e, sample, active):
        """``emitter.sample_direction(it, sample, active)`` of emitter ``e`` (a
        ``mi.UInt32`` index into ``scene.emitters()``), from :func:`emitter_triangles`:
        a triangle by area, then a uniform point on it. Returns the direction sample
        (solid-angle ``pdf``) and radiance / pdf, zero where the point faces away."""
        t = self._tri
        y = sample.y  # as Mesh::sample_position: y picks the triangle and is reused
        em, hi = t["emitter"], t["cdf_hi"]
        tri = dr.binary_search(0, dr.width(em) - 1, lambda i: (dr.gather(mi.UInt32, em, i, active) < e) | (
            (dr.gather(mi.UInt32, em, i, active) == e) & (dr.gather(mi.Float, hi, i, active) <= y)))
        lo, hi = dr.gather(mi.Float, t["cdf_lo"], tri, active), dr.gather(mi.Float, hi, tri, active)
        b = mi.warp.square_to_uniform_triangle(
            mi.Point2f(sample.x, dr.clip((y - lo) / (hi - lo), 0.0, dr.one_minus_epsilon(mi.Float))))
        n = dr.gather(mi.Normal3f, t["n"], tri, active)
        ds = dr.zeros(mi.DirectionSample3f)
        ds.p = (dr.gather(mi.Point3f, t["p0"], tri, active) + dr.gather(mi.Vector3f, t["e1"], tri, active) * b.x
                + dr.gather(mi.Vector3f, t["e2"], tri, active) * b.y)
        ds.n, ds.time = n, it.time
        uv = dr.gather(mi.ArrayXf, t["uv"], tri, active, shape=(6, dr.width(tri)))
        ds.uv = mi.Point2f(uv[0] + (uv[2] - uv[0]) * b.x + (uv[4] - uv[0]) * b.y,
                           uv[1] + (uv[3] - uv[1]) * b.x + (uv[5] - uv[1]) * b.y)
        d = ds.p - it.p
        dist2 = dr.squared_norm(d)
        ds.dist = dr.sqrt(dist2)
        ds.d = d / ds.dist
        cos = -dr.dot(ds.d, n)
        pdf = dist2 / (cos * dr.gather(mi.Float, t["area"], e, active))
        active &= (cos > 0) & dr.isfinite(pdf)
        ds.pdf = dr.select(active, pdf, 0.0)
        ds.emitter = dr.gather(mi.EmitterPtr, scene.emitters_dr(), e, active)
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.p, si.n, si.uv, si.time, si.wavelengths = ds.p, n, ds.uv, it.time, it.wavelengths
        si.sh_frame = mi.Frame3f(n)
        si.wi = si.sh_frame.to_local(-ds.d)
        return ds, dr.select(active, ds.emitter.eval(si, active) / ds.pdf, 0.0)

    def _pdf_emitter_direction(self, scene, ref, ds, active):
        """``scene.pdf_emitter_direction(ref, ds, active)`` for the grid's choice at ``ref``
        (whose ``n`` is the front normal the choice there used)."""
        if self.grid is None:
            return scene.pdf_emitter_direction(ref, ds, active)
        e = dr.gather(mi.UInt32, self._index, dr.reinterpret_array(mi.UInt32, ds.emitter), active)
        pmf = dr.gather(mi.Float, self._pmf, self._row(ref.p, ref.n) + e, active)
        if self._tri is None:
            pdf = ds.emitter.pdf_direction(ref, ds, active)
        else:  # by area, as _sample_triangles; ds.n is the face normal (no vertex normals)
            pdf = dr.square(ds.dist) / (dr.abs_dot(ds.d, ds.n) * dr.gather(mi.Float, self._tri["area"], e, active))
        return dr.select(active & dr.isfinite(pdf), pdf * pmf, 0.0)

    @dr.syntax
    def sample(self, scene, sampler, ray, medium=None, active=True):
        ctx = mi.BSDFContext()
        ray = mi.Ray3f(ray)
        L = mi.Spectrum(0.0)
        beta = mi.Spectrum(1.0)
        eta = mi.Float(1.0)
        depth = mi.UInt32(0)
        valid = mi.Bool(False)
        active = mi.Bool(active)
        prev_it = dr.zeros(mi.Interaction3f)
        prev_pdf = mi.Float(1.0)
        prev_delta = mi.Bool(True)
        max_depth, rr_depth = self.max_depth, self.rr_depth
        while dr.hint(active, label="panosuncg_path"):
            si = intersect(mi, scene, self._surfaces, ray, depth == 0, active)
            # Emitter hit by the BSDF-sampled ray: MIS against next-event estimation.
            hit_emitter = active & (si.emitter(scene) != None)  # noqa: E711 - Dr.Jit pointer test
            ds = mi.DirectionSample3f(scene, si, prev_it)
            em_pdf = self._pdf_emitter_direction(scene, prev_it, ds, hit_emitter & ~prev_delta)
            L += dr.select(hit_emitter, beta * self._mis(prev_pdf, em_pdf) * ds.emitter.eval(si, hit_emitter & (prev_pdf > 0)), 0.0)

            nxt = active & (depth + 1 < max_depth) & si.is_valid()
            bsdf = si.bsdf(ray)
            # Next-event estimation.
            active_em = nxt & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            n_front = dr.select(dr.dot(si.n, ray.d) > 0, -si.n, si.n)
            ds, em_w = self._sample_emitter_direction(scene, si, n_front, sampler.next_2d(), active_em)
            active_em &= ds.pdf != 0.0
            wo = si.to_local(ds.d)
            s1, s2 = sampler.next_1d(), sampler.next_2d()
            val, bsdf_pdf, bs, w = bsdf.eval_pdf_sample(ctx, si, wo, s1, s2, nxt)
            mis_em = dr.select(ds.delta, 1.0, self._mis(ds.pdf, bsdf_pdf))
            L += dr.select(active_em, beta * mis_em * val * em_w, 0.0)

            ray = si.spawn_ray(si.to_world(bs.wo))
            beta *= w
            eta *= bs.eta
            valid |= active & si.is_valid() & ~mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)
            prev_it = mi.Interaction3f(si)
            prev_it.n = n_front
            prev_pdf = bs.pdf
            prev_delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            depth[si.is_valid()] += 1
            # Russian roulette, as Mitsuba's path: continue with min(max(beta) eta^2, 0.95).
            beta_max = dr.max(beta)
            rr_prob = dr.minimum(beta_max * eta * eta, 0.95)
            rr_active = depth >= rr_depth
            beta[rr_active] *= dr.rcp(rr_prob)
            rr_continue = sampler.next_1d() < rr_prob
            active = nxt & (~rr_active | rr_continue) & (beta_max != 0.0)
        return L, valid, []

    def aov_names(self):
        return []

    def to_string(self):
        return f"PanoPath[max_depth={self.max_depth}, rr_depth={self.rr_depth}, grid={self.grid is not None}]"


def register(m: ModuleType) -> None:
    """Register ``panosuncg_pano`` and ``panosuncg_path`` with Mitsuba; idempotent.

    Args:
        m: the ``mitsuba`` module, its variant the one this module was imported under.
    Raises:
        PanosuncgError: if the process switched variants since (the classes subclass the
            first variant's Mitsuba classes).
    """
    global _registered
    require_variant(m, VARIANT)
    if not _registered:
        mi.register_sensor(sensors.PLUGIN, lambda props: PanoSensor(props))
        mi.register_integrator(integrator.PLUGIN, lambda props: PanoPath(props))
        _registered = True


_registered = False
