"""A path tracer that picks the light to sample by where the shading point is.

Mitsuba's ``path`` integrator picks the emitter for next-event estimation uniformly (or by
its ``sampling_weight``), the same from every point of the scene. In a multi-room
apartment most of those picks go to a light in another room, hidden behind a wall, and
the estimate of the light that matters is multiplied up by the number of emitters: with 4
emitters the direct light of a room lit by one of them has a relative standard deviation
of sqrt(3) per sample from the choice alone.

``panosuncg_path`` is Mitsuba's ``path`` estimator (next-event estimation, MIS with
BSDF sampling, the same Russian roulette, the same sampler dimensions), written with
Mitsuba's Python API, with one change: the emitter is chosen from a distribution that
depends on the voxel of the shading point and on the axis nearest its normal
(:func:`light_grid`). Each distribution is estimated once per scene by shadow rays from
random points of the voxel to random points of each emitter, and mixed with the uniform one (``uniform_fraction``),
so every emitter keeps a non-zero probability everywhere: the estimator stays unbiased
(tested: image means agree with Mitsuba's ``path``), only its variance changes.

All arrays are Dr.Jit arrays of the active Mitsuba variant; positions are world metres.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from panosuncg.errors import PanosuncgError

PLUGIN = "panosuncg_path"


def light_grid(mi: ModuleType, scene, cell: float = 0.25, points: int = 16, light_samples: int = 4,
               uniform_fraction: float = 0.15, max_rays: int = 8_000_000, seed: int = 0) -> dict:
    """Per-voxel emitter-selection probabilities for ``scene``.

    Args:
        scene: a loaded ``mi.Scene`` with at least one emitter.
        cell: voxel edge in metres, grown until the estimate needs at most ``max_rays``
            shadow rays (``cells * points * light_samples * emitters``; ~0.2 s for a
            4-emitter apartment at 0.25 m), so scenes with many lights get coarser voxels.
        points, light_samples: random points per voxel and emitter samples per point.
        uniform_fraction: weight of the uniform distribution mixed into every voxel's.
        seed: seed of the estimate (the grid is deterministic for a scene and seed).
    Returns:
        ``{"lo": [3] float, "cell": float, "dims": (nx, ny, nz), "n": emitters,
        "pmf": float32 [cells * 6 * n], "cdf": float32 [cells * 6 * n]}`` (a row of n per
        voxel and facing, voxels row-major, facings +x, -x, +y, -y, +z, -z; ``cdf``
        inclusive and exactly 1 at the end of each row), plus ``"index"``:
        int32 array mapping an emitter's registry id to its index in ``scene.emitters()``.
    """
    import drjit as dr

    emitters = scene.emitters()
    n = len(emitters)
    if n == 0:
        raise PanosuncgError("light_grid needs a scene with at least one emitter")
    bbox = scene.bbox()
    lo = np.array(bbox.min, dtype=np.float64)
    ext = np.maximum(np.array(bbox.max, dtype=np.float64) - lo, 1e-3)
    cell = float(cell)
    max_cells = max(1, max_rays // (points * light_samples * n))
    while np.prod(np.ceil(ext / cell)) > max_cells:
        cell *= 1.25
    dims = tuple(int(d) for d in np.maximum(np.ceil(ext / cell), 1))
    cells = int(np.prod(dims))

    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, cells * points)
    idx = dr.arange(mi.UInt32, cells * points) // points
    ijk = mi.Vector3f(mi.Float(idx % dims[0]), mi.Float((idx // dims[0]) % dims[1]), mi.Float(idx // (dims[0] * dims[1])))
    it = dr.zeros(mi.Interaction3f, cells * points)
    it.p = mi.Point3f(*[float(x) for x in lo]) + (ijk + mi.Vector3f(sampler.next_1d(), sampler.next_1d(), sampler.next_1d())) * cell
    # Per voxel and per facing (+x, -x, +y, -y, +z, -z: the axis nearest the shading
    # normal), each emitter's mean unoccluded contribution times the cosine at the point.
    est = np.zeros((cells, 6, n), np.float64)
    for e, emitter in enumerate(emitters):
        acc = [dr.zeros(mi.Float, cells * points) for _ in range(6)]
        for _ in range(light_samples):
            ds, spec = emitter.sample_direction(it, sampler.next_2d(), True)
            ok = (ds.pdf > 0) & ~scene.ray_test(it.spawn_ray_to(ds.p), ds.pdf > 0)
            c = dr.select(ok, mi.luminance(mi.Color3f(spec)), 0.0)
            for a in range(6):
                acc[a] += c * dr.maximum(ds.d[a // 2] * (1.0 - 2.0 * (a % 2)), 0.0)
        dr.eval(acc)  # one kernel for the six sums (block_sum would re-run it per sum)
        for a in range(6):
            est[:, a, e] = np.asarray(dr.block_sum(acc[a], points), dtype=np.float64)
    est = est.reshape(cells * 6, n)
    est = np.where(np.isfinite(est), est, 0.0)
    total = est.sum(axis=1, keepdims=True)
    share = np.divide(est, total, out=np.full_like(est, 1.0 / n), where=total > 0)
    pmf = (1.0 - uniform_fraction) * share + uniform_fraction / n
    cdf = np.cumsum(pmf, axis=1)
    cdf /= cdf[:, -1:]
    pmf = np.diff(cdf, axis=1, prepend=0.0)  # consistent with the cdf to the last bit
    reg = np.asarray(dr.reinterpret_array(mi.UInt32, scene.emitters_dr()), dtype=np.int64)
    index = np.zeros(int(reg.max(initial=0)) + 1, np.int32)
    index[reg] = np.arange(n, dtype=np.int32)
    return {"lo": lo, "cell": cell, "dims": dims, "n": n, "pmf": pmf.astype(np.float32).ravel(),
            "cdf": cdf.astype(np.float32).ravel(), "index": index}


def _make_class(mi: ModuleType) -> type:
    import drjit as dr

    class PanoPath(mi.SamplingIntegrator):
        """Mitsuba's ``path`` estimator with per-voxel emitter selection (module docstring).

        Properties: ``max_depth`` (path segments, default 8), ``rr_depth`` (default 1).
        Call :meth:`set_light_grid` with :func:`light_grid` of the scene before rendering;
        without a grid emitters are chosen uniformly, exactly as Mitsuba's ``path`` does.
        """

        def __init__(self, props):
            super().__init__(props)
            self.max_depth = int(props.get("max_depth", 8))
            self.rr_depth = int(props.get("rr_depth", 1))
            self.grid = None
            self._mi, self._dr = mi, dr  # dr.syntax rewrites `sample` without this closure

        @staticmethod
        def _mis(dr, a, b):
            """Power-heuristic MIS weight of the strategy with pdf ``a`` against ``b``."""
            a2, b2 = a * a, b * b
            w = a2 / (a2 + b2)
            return dr.detach(dr.select(dr.isfinite(w), w, 0.0))

        def set_light_grid(self, grid: dict | None) -> None:
            self.grid = grid
            if grid is not None:
                self._pmf, self._cdf = mi.Float(grid["pmf"]), mi.Float(grid["cdf"])
                self._index = mi.UInt32(grid["index"].astype(np.uint32))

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
            emitter = dr.gather(mi.EmitterPtr, scene.emitters_dr(), e, active)
            ds, spec = emitter.sample_direction(si, sample, active)
            active &= ds.pdf != 0.0
            ds.pdf *= pmf
            spec *= dr.rcp(pmf)
            occluded = scene.ray_test(si.spawn_ray_to(ds.p), active)
            return ds, dr.select(active & ~occluded, spec, 0.0)

        def _pdf_emitter_direction(self, scene, ref, ds, active):
            """``scene.pdf_emitter_direction(ref, ds, active)`` for the grid's choice at ``ref``
            (whose ``n`` is the front normal the choice there used)."""
            if self.grid is None:
                return scene.pdf_emitter_direction(ref, ds, active)
            e = dr.gather(mi.UInt32, self._index, dr.reinterpret_array(mi.UInt32, ds.emitter), active)
            pmf = dr.gather(mi.Float, self._pmf, self._row(ref.p, ref.n) + e, active)
            return dr.select(active, ds.emitter.pdf_direction(ref, ds, active) * pmf, 0.0)

        @dr.syntax
        def sample(self, scene, sampler, ray, medium=None, active=True):
            mi, dr = self._mi, self._dr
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
                si = scene.ray_intersect(ray, mi.RayFlags.All, depth == 0, active)
                # Emitter hit by the BSDF-sampled ray: MIS against next-event estimation.
                hit_emitter = active & (si.emitter(scene) != None)  # noqa: E711 - Dr.Jit pointer test
                ds = mi.DirectionSample3f(scene, si, prev_it)
                em_pdf = self._pdf_emitter_direction(scene, prev_it, ds, hit_emitter & ~prev_delta)
                L += dr.select(hit_emitter, beta * self._mis(dr, prev_pdf, em_pdf) * ds.emitter.eval(si, hit_emitter & (prev_pdf > 0)), 0.0)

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
                mis_em = dr.select(ds.delta, 1.0, self._mis(dr, ds.pdf, bsdf_pdf))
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

    return PanoPath


_registered: dict[str, type] = {}


def register_integrators(mi: ModuleType) -> None:
    """Register ``panosuncg_path`` with Mitsuba (idempotent per variant)."""
    variant = mi.variant()
    if variant in _registered:
        return
    cls = _make_class(mi)
    mi.register_integrator(PLUGIN, lambda props: cls(props))
    _registered[variant] = cls

