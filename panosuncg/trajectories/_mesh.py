"""Get the triangle mesh of whatever the user handed us: a Scene, a mesh, a directory or a file."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import trimesh

from panosuncg.errors import PanosuncgError

# glTF is y-up: glTF (x, y, z) = world (x, z, -y) (SPEC section 5); this undoes it.
_GLTF_TO_WORLD = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)


def as_mesh(obj) -> tuple[trimesh.Trimesh, str | None]:
    """(mesh in world z-up metres, scene id or None) for a Scene, Trimesh, scene dir or mesh file.

    A directory is loaded with :func:`panosuncg.scenes.load_scene`; a mesh file with
    trimesh (``.glb``/``.gltf`` are converted from glTF's y-up to the world's z-up).
    """
    if isinstance(obj, trimesh.Trimesh):
        return obj, None
    if isinstance(obj, str | os.PathLike):
        path = Path(obj)
        if path.is_dir():
            from panosuncg.scenes import load_scene

            return as_mesh(load_scene(path))[0], path.name
        if not path.is_file():
            raise PanosuncgError("no such scene directory or mesh file", path)
        try:
            mesh = trimesh.load(path, force="mesh")
        except Exception as exc:  # noqa: BLE001 - trimesh raises many types for bad files
            raise PanosuncgError(f"unreadable mesh ({exc})", path) from None
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise PanosuncgError("file holds no triangles", path)
        if path.suffix.lower() in (".glb", ".gltf"):
            mesh.apply_transform(_GLTF_TO_WORLD)
        return mesh, path.stem
    if hasattr(obj, "mesh"):
        mesh = obj.mesh()
        scene_id = getattr(obj, "scene_id", None) or getattr(obj, "id", None) or getattr(obj, "name", None)
        return mesh, None if scene_id is None else str(scene_id)
    raise PanosuncgError(f"expected a Scene, a trimesh.Trimesh or a path, got {type(obj).__name__}")
