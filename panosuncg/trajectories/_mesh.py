"""Get the triangle mesh of whatever the user handed us: a Scene, a mesh, a directory or a file."""

from __future__ import annotations

import os
from pathlib import Path

import trimesh

from panosuncg.errors import PanosuncgError


def as_mesh(obj) -> tuple[trimesh.Trimesh, str | None]:
    """(mesh in world z-up metres, scene id or None) for a Scene, Trimesh, scene dir or mesh file.

    A directory is loaded with :func:`panosuncg.scenes.load_scene`; a mesh file is imported
    as ``scene import`` does (:func:`panosuncg.scenes.import_mesh`: same checks, same up
    axis, units and floor at z = 0).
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
        from panosuncg.scenes import import_mesh  # the validation of ``scene import``, one path

        return import_mesh(path).mesh(), path.stem
    if hasattr(obj, "mesh"):
        mesh = obj.mesh()
        scene_id = getattr(obj, "scene_id", None) or getattr(obj, "id", None) or getattr(obj, "name", None)
        return mesh, None if scene_id is None else str(scene_id)
    raise PanosuncgError(f"expected a Scene, a trimesh.Trimesh or a path, got {type(obj).__name__}")
