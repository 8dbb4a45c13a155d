"""Surface interactions from a flat triangle table, without Mitsuba's per-shape call.

``scene.ray_intersect`` finds the hit with Embree, then fills the ``SurfaceInteraction3f``
through a virtual call on the hit shape (``Mesh::compute_surface_interaction``). With one
Mitsuba mesh per scene object that call has dozens of targets, and in the LLVM backend a
packet whose rays hit k different shapes runs the call k times under masks. panosuncg's
scenes are flat triangle meshes (no vertex normals), so the same record can be filled from
one table of every triangle of the scene, gathered by (shape, primitive): no virtual call.
:func:`intersect` does that with Mitsuba's own formulas, operation for operation, so the
record is the same to the last bit (tested). Why, and what it gains:
``docs/design/rendering.md``, "Surface table".

Positions are world metres; all arrays of :func:`surface_table` are numpy, those of
:func:`to_device` Dr.Jit arrays of the active variant.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

FIELDS = ("p0", "p1", "p2", "uv0", "uv1", "uv2")


def surface_table(mi: ModuleType, scene, max_triangles: int = 8_000_000) -> dict[str, np.ndarray] | None:
    """Every triangle of ``scene`` in one table, indexed by ``offset[shape] + prim_index``.

    Args:
        max_triangles: above this many triangles (a large imported mesh) the table's
            64 bytes per triangle are not spent: ``None``.
    Returns:
        ``None`` unless every shape is a ``mi.Mesh`` without vertex normals and there are
        at most ``max_triangles`` (then :func:`intersect` leaves the work to Mitsuba).
        Otherwise, for the T triangles:
        ``"p0"``, ``"p1"``, ``"p2"`` float32 [T, 3] (vertices, world metres), ``"uv0"``,
        ``"uv1"``, ``"uv2"`` float32 [T, 2] (their texture coordinates; Mitsuba's
        barycentric convention (0, 0), (1, 0), (0, 1) for a mesh without them), ``"flip"``
        float32 [T] (-1 where the mesh flips its normals, else 1) and ``"offset"``
        uint32 [max shape registry id + 1] (first row of each shape).
    """
    import drjit as dr

    shapes = scene.shapes()
    if not shapes or not all(isinstance(s, mi.Mesh) and not s.has_vertex_normals() for s in shapes):
        return None
    if sum(s.face_count() for s in shapes) > max_triangles:
        return None
    reg = np.asarray(dr.reinterpret_array(mi.UInt32, scene.shapes_dr()), dtype=np.int64)
    offset = np.zeros(int(reg.max()) + 1, np.uint32)
    rows: dict[str, list[np.ndarray]] = {k: [] for k in (*FIELDS, "flip")}
    start = 0
    for shape, r in zip(shapes, reg, strict=True):
        params = mi.traverse(shape)
        v = np.asarray(params["vertex_positions"], dtype=np.float32).reshape(-1, 3)
        f = np.asarray(params["faces"], dtype=np.int64).reshape(-1, 3)
        if shape.has_vertex_texcoords():
            uv = np.asarray(params["vertex_texcoords"], dtype=np.float32).reshape(-1, 2)[f]
        else:
            uv = np.broadcast_to(np.array([[0, 0], [1, 0], [0, 1]], np.float32), (len(f), 3, 2))
        for k in range(3):
            rows[f"p{k}"].append(v[f[:, k]])
            rows[f"uv{k}"].append(uv[:, k])
        rows["flip"].append(np.full(len(f), -1.0 if shape.has_flipped_normals() else 1.0, np.float32))
        offset[r] = start
        start += len(f)
    out = {k: np.concatenate(v).astype(np.float32) for k, v in rows.items()}
    out["offset"] = offset
    return out


def to_device(mi: ModuleType, table: dict[str, np.ndarray] | None) -> dict | None:
    """:func:`surface_table`'s arrays as flat Dr.Jit arrays (``None`` stays ``None``)."""
    if table is None:
        return None
    return {k: mi.UInt32(v) if v.dtype == np.uint32 else mi.Float(v.ravel()) for k, v in table.items()}


def intersect(mi: ModuleType, scene, surfaces: dict | None, ray, coherent=False, active=True):
    """``scene.ray_intersect(ray, mi.RayFlags.All, coherent, active)`` from the table.

    Args:
        surfaces: :func:`to_device` of the scene's :func:`surface_table`; ``None`` calls
            Mitsuba's ``ray_intersect``.
        ray: ``mi.Ray3f`` (world metres).
    Returns:
        ``mi.SurfaceInteraction3f`` with the fields Mitsuba's mesh fills (position, face
        normal, uv, dp/duv, shading frame, wi, shape, primitive, t, time, wavelengths);
        ``t`` is infinite where nothing is hit.
    """
    import drjit as dr

    if surfaces is None:
        return scene.ray_intersect(ray, mi.RayFlags.All, coherent, active)
    pi = scene.ray_intersect_preliminary(ray, coherent, active)
    valid = mi.Bool(active) & pi.is_valid()
    t = surfaces
    tri = dr.gather(mi.UInt32, t["offset"], dr.reinterpret_array(mi.UInt32, pi.shape), valid) + pi.prim_index
    p0, p1, p2 = (dr.gather(mi.Point3f, t[k], tri, valid) for k in ("p0", "p1", "p2"))
    uv0, uv1, uv2 = (dr.gather(mi.Point2f, t[k], tri, valid) for k in ("uv0", "uv1", "uv2"))
    b1, b2 = pi.prim_uv.x, pi.prim_uv.y
    b0 = 1.0 - b1 - b2

    # Mesh::compute_surface_interaction, in its order of operations. Where nothing is hit,
    # Mitsuba's virtual call leaves the record zero (Embree's barycentrics there are
    # undefined): hence the selects on `valid`.
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.p = dr.select(valid, dr.fma(p0, b0, dr.fma(p1, b1, p2 * b2)), 0.0)
    si.t = dr.select(valid, pi.t, dr.inf)
    dp0, dp1 = p1 - p0, p2 - p0
    n = dr.normalize(dr.cross(dp0, dp1))
    si.uv = dr.select(valid, dr.fma(uv2, b2, dr.fma(uv1, b1, uv0 * b0)), 0.0)
    duv0, duv1 = uv1 - uv0, uv2 - uv0
    det = dr.fma(duv0.x, duv1.y, -(duv0.y * duv1.x))
    inv_det = dr.rcp(det)
    du, dv = mi.coordinate_system(mi.Normal3f(n))
    dp_du = dr.select(det != 0.0, dr.fma(duv1.y, dp0, -(duv0.y * dp1)) * inv_det, du)
    dp_dv = dr.select(det != 0.0, dr.fma(-duv1.x, dp0, duv0.x * dp1) * inv_det, dv)
    si.dp_du, si.dp_dv = dr.select(valid, dp_du, 0.0), dr.select(valid, dp_dv, 0.0)
    si.n = mi.Normal3f(dr.select(valid, n * dr.gather(mi.Float, t["flip"], tri, valid), 0.0))
    si.sh_frame.n = si.n
    # SurfaceInteraction::finalize_surface_interaction.
    si.shape = dr.select(valid, pi.shape, dr.zeros(mi.ShapePtr))
    si.prim_index = dr.select(valid, pi.prim_index, 0)
    si.initialize_sh_frame()
    si.wi = dr.select(valid, si.sh_frame.to_local(-ray.d), -ray.d)
    si.time, si.wavelengths = ray.time, ray.wavelengths
    return si
