"""Procedural furniture: parts, item builders, the placement engine and room programs.

- :mod:`~panosuncg.scenes.furniture.parts`: :class:`Item` and its part meshes (boards,
  legs, handles, cushions, bevels);
- :mod:`~panosuncg.scenes.furniture.dimensions`: the size tables the builders draw from;
- :mod:`~panosuncg.scenes.furniture.items`: one builder per kind of object;
- :mod:`~panosuncg.scenes.furniture.placement`: :class:`RoomFurnisher`, which places items
  in a room and keeps door corridors and the room's free centre clear;
- :mod:`~panosuncg.scenes.furniture.programs`: which objects each room type gets
  (:data:`PROGRAMS`, :func:`furnish_room`).
"""

from panosuncg.scenes.furniture.parts import Item
from panosuncg.scenes.furniture.placement import Placed, RoomFurnisher
from panosuncg.scenes.furniture.programs import PROGRAMS, furnish_room

__all__ = ["PROGRAMS", "Item", "Placed", "RoomFurnisher", "furnish_room"]
