"""Trimesh <-> Mitsuba mesh conversion (a labelled box room for tests: :mod:`panosuncg.testing`).

Shape keys follow the scenes stage's convention (:mod:`panosuncg.scenes.shapekeys`).
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
import trimesh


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
