"""Plain data of a scene: labelled meshes and the floor plan (rooms, doors, windows)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from panosuncg.scenes.geom import Mesh, world_uv


@dataclass
class SceneObject:
    """One labelled mesh with one material, world frame (z up, metres).

    An object made of several materials (a bed: frame, mattress, pillows) is several
    SceneObjects sharing ``instance``.

    Attributes:
        name: ``"<class>#<instance>/<part>"``, also the glTF node name.
        semantic: class id (:data:`panosuncg.scenes.CLASSES`).
        instance: object instance id within the scene (>= 1).
        vertices: float32 [N, 3]; faces: int32 [M, 3] (CCW = outward);
        uv: float32 [N, 2], 1 unit = ``materials[material].texture_size_m`` metres.
        material: index into ``Scene.materials``.
        emission: linear RGB radiance if this is an emitter (ceiling light, window view).
    """

    name: str
    semantic: int
    instance: int
    vertices: np.ndarray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    uv: np.ndarray = field(repr=False)
    material: int
    emission: tuple[float, float, float] | None = None


def make_object(name: str, semantic: int, instance: int, mesh: Mesh, material: int, size_m: float,
                emission=None) -> SceneObject:
    """SceneObject from a mesh, with per-face split vertices and world-scale UVs."""
    v, f, uv = world_uv(mesh[0], mesh[1], size_m)
    return SceneObject(name, semantic, instance, v, f, uv, material,
                       None if emission is None else tuple(float(c) for c in emission))


@dataclass
class Door:
    """A wall opening. ``axis`` 0: the wall runs along x; 1: along y. ``rooms[1] == -1``: entrance."""

    center: tuple[float, float]
    axis: int
    width: float
    height: float
    rooms: tuple[int, int]


@dataclass
class Window:
    """A window opening in an exterior wall of ``room``; ``normal`` points outside."""

    room: int
    center: tuple[float, float]
    axis: int
    width: float
    sill: float
    top: float
    normal: tuple[float, float]


@dataclass
class Room:
    """A room. ``polygon``: wall-centreline outline [(x, y)], CCW; ``interior``: the free floor
    inside the walls; ``centre``: a point of the free centre kept clear of furniture."""

    index: int
    type: str
    polygon: list[tuple[float, float]]
    interior: list[tuple[float, float]]
    ceiling_height: float
    centre: tuple[float, float]
    area: float
