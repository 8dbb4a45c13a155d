"""scene.glb: one glTF node per SceneObject, named ``<class>#<instance>/<part>``.

glTF is y up: glTF (x, y, z) = world (x, z, -y) (a proper rotation, so winding is
kept; Blender undoes it on import). Mesh extras carry ``semantic``, ``instance``,
``class`` and, for emitters, the linear ``emission`` radiance; textures are embedded PNGs with the materials' UVs.
"""

from __future__ import annotations

import os

import numpy as np

from panosuncg.fileio import atomic_path
from panosuncg.scenes.classes import CLASS_NAME

WORLD_TO_GLTF = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def _pbr(material, emission):
    from PIL import Image
    from trimesh.visual.material import PBRMaterial

    metallic = 1.0 if material.kind == "roughconductor" else 0.0
    rough = float(material.roughness) if material.kind != "diffuse" else 0.9
    tex = None if material.texture is None else Image.fromarray(material.texture)
    emissive = None
    if emission is not None:
        emissive = [float(min(1.0, c)) for c in emission]
    return PBRMaterial(name=material.name, baseColorTexture=tex,
                       baseColorFactor=[*(float(c) for c in material.color), 1.0] if tex is None else None,
                       metallicFactor=metallic, roughnessFactor=rough, emissiveFactor=emissive,
                       emissiveTexture=tex if emission is not None else None, doubleSided=True)


def to_trimesh_scene(scene):
    """The scene as a ``trimesh.Scene`` in glTF's y-up frame, with textures and labels."""
    import trimesh
    from trimesh.visual import TextureVisuals

    ts = trimesh.Scene()
    cache: dict = {}
    for o in scene.objects:
        key = (o.material, o.emission)
        if key not in cache:
            cache[key] = _pbr(scene.materials[o.material], o.emission)
        uv = o.uv.astype(np.float64).copy()
        uv[:, 1] = 1.0 - uv[:, 1]  # trimesh flips v on glTF export
        mesh = trimesh.Trimesh(o.vertices.astype(np.float64) @ WORLD_TO_GLTF.T, o.faces, process=False,
                               visual=TextureVisuals(uv=uv, material=cache[key]))
        mesh.metadata = {"semantic": int(o.semantic), "instance": int(o.instance),
                         "class": CLASS_NAME.get(o.semantic, "unknown")}
        if o.emission is not None:
            mesh.metadata["emission"] = [float(c) for c in o.emission]
        ts.add_geometry(mesh, node_name=o.name, geom_name=o.name)
    return ts


def write_glb(scene, path: str | os.PathLike) -> None:
    """Write ``scene`` as a binary glTF file, atomically."""
    data = to_trimesh_scene(scene).export(file_type="glb")
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
