"""Procedural furnished indoor scenes (the SUNCG replacement) and scene import.

Public API: :data:`CLASSES` / :func:`class_table` (fixed label table),
:class:`SceneConfig`, :func:`load_preset`, :func:`load_config`,
:func:`generate_scene`, :class:`Scene` (+ :class:`SceneObject`, :class:`Material`),
:func:`save_scene`, :func:`load_scene`, :func:`export_mesh`, :func:`import_mesh`,
:func:`to_mitsuba`, :func:`shape_labels`; geometry-only checks :func:`free_space_map`,
:func:`unreachable_rooms`, :func:`intersections`. World frame z up, metres (SPEC section 1).
"""

from panosuncg.scenes.classes import CLASS_ID, CLASS_NAME, CLASSES, class_table
from panosuncg.scenes.config import SceneConfig, load_config, load_preset, preset_names
from panosuncg.scenes.materials import Material
from panosuncg.scenes.mitsuba import to_mitsuba
from panosuncg.scenes.model import Door, Room, SceneObject, Window
from panosuncg.scenes.scene import Scene, export_mesh, generate_scene, load_scene, save_scene
from panosuncg.scenes.shapekeys import shape_labels
from panosuncg.scenes.validate import free_space_map, intersections, unreachable_rooms


def import_mesh(*args, **kwargs):
    """See :func:`panosuncg.scenes.importer.import_mesh`."""
    from panosuncg.scenes.importer import import_mesh as _import

    return _import(*args, **kwargs)


__all__ = [
    "CLASSES", "CLASS_ID", "CLASS_NAME", "class_table", "SceneConfig", "load_config", "load_preset",
    "preset_names", "Material", "SceneObject", "Room", "Door", "Window", "Scene", "generate_scene",
    "save_scene", "load_scene", "export_mesh", "import_mesh", "to_mitsuba", "shape_labels",
    "free_space_map", "unreachable_rooms", "intersections",
]
