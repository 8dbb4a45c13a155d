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

When every emitter is an ``area`` emitter on a triangle mesh (all of panosuncg's scenes),
the chosen emitter is also sampled here, from a flat table of its triangles
(:func:`emitter_triangles`): uniformly by area, as Mitsuba's ``Mesh::sample_position``
does and drawing the same points, but without Mitsuba's virtual emitter and shape calls
(faster where paths run their full length: docs/design/plugins.md). The MIS weight of a light hit by a BSDF ray uses the same table, so the
two strategies' densities stay consistent.

The sun of a daylit scene (:mod:`panosuncg.scenes.daylight`) is one more light of the
voxel choice, after the scene's emitters: a delta light of direction ``d`` and irradiance
``E``, so a point that picks it (probability ``pmf``) adds ``f cos E / pmf`` if it sees the
sun. Mitsuba's shadow rays stop at any surface, and the window panels (emitters standing
for the sky behind the glass) sit in the sun's way; :func:`sun_visible` traces the ray and
lets it through when the first hit is such a portal. BSDF-sampled rays never hit a delta
light, so the sun needs no MIS weight; the voxel estimate favours it where it shines in.

The plugin class itself is :class:`panosuncg.render.plugins.PanoPath`; this module holds
what it runs and needs no Mitsuba variant at import. All arrays are Dr.Jit arrays of the
active Mitsuba variant; positions are world metres.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from panosuncg.errors import PanosuncgError

PLUGIN = "panosuncg_path"


def light_grid(mi: ModuleType, scene, cell: float = 0.25, points: int = 16, light_samples: int = 4,
               uniform_fraction: float = 0.15, max_rays: int = 8_000_000, seed: int = 0,
               sun: dict | None = None) -> dict:
    """Per-voxel emitter-selection probabilities for ``scene``.

    Args:
        scene: a loaded ``mi.Scene`` with at least one emitter.
        cell: voxel edge in metres, grown until the estimate needs at most ``max_rays``
            shadow rays (``cells * points * light_samples * emitters``), so scenes with many lights get coarser voxels.
        points, light_samples: random points per voxel and emitter samples per point.
        uniform_fraction: weight of the uniform distribution mixed into every voxel's.
        seed: seed of the estimate (the grid is deterministic for a scene and seed).
        sun: :func:`sun_light` of the scene, or None: the sun becomes light ``n - 1`` of every
            row (after the scene's emitters), its share estimated with :func:`sun_visible`.
    Returns:
        ``{"lo": [3] float, "cell": float, "dims": (nx, ny, nz), "n": emitters,
        "pmf": float32 [cells * 6 * n], "cdf": float32 [cells * 6 * n]}`` (a row of n per
        voxel and facing, voxels row-major, facings +x, -x, +y, -y, +z, -z; ``cdf``
        inclusive and exactly 1 at the end of each row), plus ``"index"``:
        int32 array mapping an emitter's registry id to its index in ``scene.emitters()``.
    """
    import drjit as dr

    emitters = scene.emitters()
    n = len(emitters) + (sun is not None)
    if len(emitters) == 0:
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
    if sun is not None:
        d = mi.Vector3f(*[float(x) for x in sun["direction"]])
        vis = dr.select(sun_visible(mi, scene, sun["portals"], it.spawn_ray(d), True), float(sun["luminance"]), 0.0)
        dr.eval(vis)
        for a in range(6):
            est[:, a, n - 1] = np.asarray(dr.block_sum(vis, points), dtype=np.float64) * light_samples * max(
                float(sun["direction"][a // 2]) * (1.0 - 2.0 * (a % 2)), 0.0)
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
    index[reg] = np.arange(len(reg), dtype=np.int32)
    return {"lo": lo, "cell": cell, "dims": dims, "n": n, "pmf": pmf.astype(np.float32).ravel(),
            "cdf": cdf.astype(np.float32).ravel(), "index": index, "triangles": emitter_triangles(mi, scene),
            "sun": sun}


def sun_light(mi: ModuleType, scene, direction, irradiance, portal_shapes) -> dict:
    """The sun for :func:`light_grid` and the integrator.

    Args:
        direction: [3] unit vector towards the sun (world).
        irradiance: [3] linear RGB irradiance on a surface facing the sun.
        portal_shapes: the loaded scene's shapes the sun shines through (window panels:
            their emission stands for the sky behind the glass, which the sun crosses).
    Returns:
        ``{"direction", "irradiance", "luminance", "portals"}``; ``portals`` is a
        ``mi.UInt32`` (1 for a portal) indexed by shape registry id.
    """
    import drjit as dr

    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    ids = np.asarray(dr.reinterpret_array(mi.UInt32, scene.shapes_dr()), dtype=np.int64)
    table = np.zeros(int(ids.max(initial=0)) + 1, bool)
    wanted = {id(s) for s in portal_shapes}
    for shape, sid in zip(scene.shapes(), ids, strict=True):
        table[sid] = id(shape) in wanted
    e = np.asarray(irradiance, dtype=np.float64)
    return {"direction": d, "irradiance": e, "luminance": float(e @ [0.2126, 0.7152, 0.0722]),
            "portals": mi.UInt32(table.astype(np.uint32))}


def sun_visible(mi: ModuleType, scene, portals, ray, active):
    """Whether the sun is seen along ``ray`` (towards the sun): nothing is hit, or the first
    hit is a portal shape (``portals``: :func:`sun_light`'s table). A glass pane or
    sky panel must not cast a shadow, which Mitsuba's ``ray_test`` would make it do."""
    import drjit as dr

    pi = scene.ray_intersect_preliminary(ray, False, active)
    hit = pi.is_valid()
    sid = dr.reinterpret_array(mi.UInt32, pi.shape)
    return active & (~hit | (dr.gather(mi.UInt32, portals, sid, active & hit) != 0))


def emitter_triangles(mi: ModuleType, scene) -> dict | None:
    """The triangles of ``scene``'s emitters as flat arrays, for sampling them by area.

    Returns:
        ``None`` unless every emitter is attached to a ``mi.Mesh`` of non-zero area
        without vertex normals (an ``area`` emitter; otherwise the integrator leaves
        sampling to Mitsuba). Otherwise, for the T triangles of all emitters in
        ``scene.emitters()`` order: ``"emitter"``
        uint32 [T] (index of the triangle's emitter), ``"cdf_lo"`` / ``"cdf_hi"`` float32
        [T] (the triangle's share of its emitter's area as an interval of [0, 1], the
        last one of each emitter ending exactly at 1), ``"p0"``, ``"e1"``, ``"e2"``,
        ``"n"`` float32 [T, 3] (first vertex, the two edges from it, the unit normal on
        the emitting side; world metres), ``"uv"`` float32 [T, 6] (texture coordinates
        of the three vertices; barycentrics when the mesh has none) and ``"area"``
        float32 [E] (each emitter's total area, m^2).
    """
    rows: dict[str, list[np.ndarray]] = {k: [] for k in ("emitter", "cdf_lo", "cdf_hi", "p0", "e1", "e2", "n", "uv")}
    area = []
    for e, emitter in enumerate(scene.emitters()):
        shape = emitter.get_shape()
        if not isinstance(shape, mi.Mesh) or shape.has_vertex_normals():
            return None  # (the MIS pdf of a light hit takes the hit's normal for the face normal)
        params = mi.traverse(shape)
        v = np.asarray(params["vertex_positions"], dtype=np.float64).reshape(-1, 3)
        f = np.asarray(params["faces"], dtype=np.int64).reshape(-1, 3)
        p0, e1, e2 = v[f[:, 0]], v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
        cross = np.cross(e1, e2)
        a = 0.5 * np.linalg.norm(cross, axis=1)
        if not a.sum() > 0:
            return None
        if shape.has_vertex_texcoords():
            uv = np.asarray(params["vertex_texcoords"], dtype=np.float64).reshape(-1, 2)[f].reshape(-1, 6)
        else:  # Mitsuba's convention: uv = barycentrics (b1, b2)
            uv = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 1.0], (len(f), 1))
        cdf = np.cumsum(a) / a.sum()
        cdf[-1] = 1.0
        rows["emitter"].append(np.full(len(f), e, np.uint32))
        rows["cdf_lo"].append(np.concatenate([[0.0], cdf[:-1]]))
        rows["cdf_hi"].append(cdf)
        rows["p0"].append(p0)
        rows["e1"].append(e1)
        rows["e2"].append(e2)
        # Zero-area triangles are never chosen (empty cdf interval); any unit normal will do.
        n = np.divide(cross, 2 * a[:, None], out=np.tile([0.0, 0.0, 1.0], (len(f), 1)), where=a[:, None] > 0)
        rows["n"].append(-n if shape.has_flipped_normals() else n)
        rows["uv"].append(uv)
        area.append(a.sum())
    if not area:
        return None
    out = {k: np.concatenate(v).astype(np.uint32 if k == "emitter" else np.float32) for k, v in rows.items()}
    out["area"] = np.asarray(area, np.float32)
    return out
