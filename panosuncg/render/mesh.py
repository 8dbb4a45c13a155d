"""Trimesh <-> Mitsuba mesh conversion (a labelled box room for tests: :mod:`panosuncg.testing`).

Shape keys follow the scenes stage's convention ``obj{instance:05d}_{semantic:03d}_{k}``;
:func:`labels_from_keys` recovers ``(semantic, instance)`` from such keys.
"""

from __future__ import annotations

import re
from types import ModuleType

import numpy as np
import trimesh

_KEY = re.compile(r"^obj(\d{5})_(\d{3})_(\d+)$")


def labels_from_keys(keys) -> dict[str, tuple[int, int]]:
    """``{shape key: (semantic, instance)}`` for keys named ``obj{inst}_{sem}_{k}``; others skipped."""
    out = {}
    for key in keys:
        m = _KEY.match(key)
        if m:
            out[key] = (int(m.group(2)), int(m.group(1)))
    return out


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
