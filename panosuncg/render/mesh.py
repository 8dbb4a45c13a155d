"""Trimesh <-> Mitsuba mesh conversion and a small labelled box room for tests and benches.

Shape keys follow the scenes stage's convention (:mod:`panosuncg.scenes.shapekeys`).
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
import trimesh

from panosuncg.scenes.shapekeys import parse_shape_key, shape_labels


def trimesh_to_mitsuba(mi: ModuleType, mesh: trimesh.Trimesh, name: str, bsdf: dict | None = None):
    """A ``mi.Mesh`` with the same vertices and faces (flat, no vertex normals).

    Args:
        mesh: triangle mesh in world coordinates (metres, z up).
        name: Mitsuba id of the shape.
        bsdf: optional ``mi.load_dict`` BSDF dict (default diffuse grey).
    """
    props = mi.Properties()
    if bsdf is not None:
        props["bsdf"] = mi.load_dict(bsdf)
    m = mi.Mesh(name, len(mesh.vertices), len(mesh.faces), props=props, has_vertex_normals=False)
    params = mi.traverse(m)
    params["vertex_positions"] = np.asarray(mesh.vertices, dtype=np.float32).ravel()
    params["faces"] = np.asarray(mesh.faces, dtype=np.uint32).ravel()
    params.update()
    return m


def box_room(size=(6.0, 4.0, 2.8)) -> tuple[dict, trimesh.Trimesh]:
    """A closed room with a few labelled boxes and a ceiling light, as plain meshes.

    Returns:
        ``(parts, mesh)``: ``parts`` maps shape key -> (trimesh.Trimesh, rgb albedo,
        emission or None); ``mesh`` is the concatenated twin with per-face
        ``face_attributes["semantic"]`` / ``["instance"]`` (int32 [F]).
        The room spans x in [0, sx], y in [0, sy], z in [0, sz] (world z up).
    """
    sx, sy, sz = size
    parts: dict[str, tuple[trimesh.Trimesh, tuple, tuple | None]] = {}

    def quad(c0, c1, c2, c3):
        return trimesh.Trimesh(vertices=np.array([c0, c1, c2, c3], float), faces=[[0, 1, 2], [0, 2, 3]], process=False)

    # Room surfaces, normals facing inward; semantic ids: 1 floor, 2 wall, 3 ceiling.
    parts["obj00001_001_0"] = (quad((0, 0, 0), (sx, 0, 0), (sx, sy, 0), (0, sy, 0)), (0.6, 0.5, 0.4), None)
    parts["obj00003_003_0"] = (quad((0, 0, sz), (0, sy, sz), (sx, sy, sz), (sx, 0, sz)), (0.8, 0.8, 0.8), None)
    walls = [
        quad((0, 0, 0), (0, 0, sz), (sx, 0, sz), (sx, 0, 0)),
        quad((sx, 0, 0), (sx, 0, sz), (sx, sy, sz), (sx, sy, 0)),
        quad((sx, sy, 0), (sx, sy, sz), (0, sy, sz), (0, sy, 0)),
        quad((0, sy, 0), (0, sy, sz), (0, 0, sz), (0, 0, 0)),
    ]
    for k, w in enumerate(walls):
        parts[f"obj00002_002_{k}"] = (w, (0.7, 0.7, 0.65), None)
    boxes = [  # (centre xyz, extents, semantic, colour)
        ((1.2, 1.0, 0.4), (0.8, 0.6, 0.8), 5, (0.2, 0.3, 0.7)),
        ((4.5, 3.0, 0.25), (1.2, 0.8, 0.5), 6, (0.7, 0.2, 0.2)),
        ((4.0, 0.8, 0.9), (0.5, 0.5, 1.8), 7, (0.2, 0.6, 0.3)),
    ]
    for i, (c, e, sem, col) in enumerate(boxes):
        b = trimesh.creation.box(extents=e)
        b.apply_translation(c)
        parts[f"obj{10 + i:05d}_{sem:03d}_0"] = (b, col, None)
    lamp = quad(  # winding faces down
        (sx / 2 - 0.4, sy / 2 - 0.4, sz - 0.01), (sx / 2 - 0.4, sy / 2 + 0.4, sz - 0.01),
                (sx / 2 + 0.4, sy / 2 + 0.4, sz - 0.01), (sx / 2 + 0.4, sy / 2 - 0.4, sz - 0.01))
    parts["obj00020_004_0"] = (lamp, (0.9, 0.9, 0.9), (12.0, 11.0, 10.0))

    meshes, sem, inst = [], [], []
    for key, (m, _, _) in parts.items():
        s, i = parse_shape_key(key)
        meshes.append(m)
        sem.append(np.full(len(m.faces), s, np.int32))
        inst.append(np.full(len(m.faces), i, np.int32))
    twin = trimesh.util.concatenate(meshes)
    twin.face_attributes["semantic"] = np.concatenate(sem)
    twin.face_attributes["instance"] = np.concatenate(inst)
    return parts, twin


def box_room_mitsuba(mi: ModuleType, size=(6.0, 4.0, 2.8)) -> tuple[dict, dict[str, tuple[int, int]], trimesh.Trimesh]:
    """:func:`box_room` as an ``mi.load_dict`` scene dict (no sensor or integrator).

    Returns:
        ``(scene_dict, shape_labels, twin_mesh)``.
    """
    parts, twin = box_room(size)
    d: dict = {"type": "scene"}
    for key, (m, col, emission) in parts.items():
        if emission is not None:
            d[key] = _emitting_rectangle(mi, np.asarray(m.vertices), emission)
        else:
            bsdf = {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(col)}}
            d[key] = trimesh_to_mitsuba(mi, m, key, bsdf)
    return d, shape_labels(parts), twin


def _emitting_rectangle(mi: ModuleType, quad: np.ndarray, emission) -> dict:
    """A Mitsuba ``rectangle`` with an area emitter covering the quad [4, 3] (corners in order)."""
    c = quad.mean(axis=0)
    a = (quad[1] - quad[0]) / 2
    b = (quad[3] - quad[0]) / 2
    n = np.cross(a, b)  # the quad's winding normal; the rectangle emits along its local +z
    n /= np.linalg.norm(n)
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = a, b, n, c
    return {
        "type": "rectangle",
        "to_world": mi.ScalarTransform4f(M.tolist()),
        "emitter": {"type": "area", "radiance": {"type": "rgb", "value": list(emission)}},
    }
