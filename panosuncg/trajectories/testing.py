"""Box-built test scenes: rooms on a grid with door gaps and furniture, as one trimesh.

They make the trajectory tests and benchmarks independent of the scene generator:
only triangles, like an imported mesh (world z-up, metres, floor top at z = 0).
"""

from __future__ import annotations

import numpy as np
import trimesh


def _box(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))


def box_rooms(
    nx: int = 2,
    ny: int = 1,
    room: float = 4.0,
    wall: float = 0.1,
    height: float = 2.6,
    door: float = 0.9,
    door_height: float = 2.05,
    furniture: bool = True,
    ceiling: bool = True,
) -> trimesh.Trimesh:
    """A grid of ``nx`` x ``ny`` square rooms (``room`` m inside) starting at the origin.

    Interior walls have a door gap of width ``door`` in their middle, with a lintel
    above ``door_height``. With ``furniture``, each room holds a table (0.75 m high,
    1.2 x 0.8 m) and a tall shelf (0.5 x 0.4 x 1.8 m) in fixed spots.
    """
    parts = []
    pitch = room + wall
    W, H = nx * pitch + wall, ny * pitch + wall
    parts.append(_box((0, 0, -0.1), (W, H, 0.0)))  # floor slab
    if ceiling:
        parts.append(_box((0, 0, height), (W, H, height + 0.1)))
    for i in range(nx + 1):  # walls at constant x
        x0 = i * pitch
        for j in range(ny):
            y0, y1 = j * pitch, (j + 1) * pitch + wall
            if 0 < i < nx:
                ym = (y0 + y1) / 2
                parts.append(_box((x0, y0, 0), (x0 + wall, ym - door / 2, height)))
                parts.append(_box((x0, ym + door / 2, 0), (x0 + wall, y1, height)))
                parts.append(_box((x0, ym - door / 2, door_height), (x0 + wall, ym + door / 2, height)))
            else:
                parts.append(_box((x0, y0, 0), (x0 + wall, y1, height)))
    for j in range(ny + 1):  # walls at constant y
        y0 = j * pitch
        for i in range(nx):
            x0, x1 = i * pitch, (i + 1) * pitch + wall
            if 0 < j < ny:
                xm = (x0 + x1) / 2
                parts.append(_box((x0, y0, 0), (xm - door / 2, y0 + wall, height)))
                parts.append(_box((xm + door / 2, y0, 0), (x1, y0 + wall, height)))
                parts.append(_box((xm - door / 2, y0, door_height), (xm + door / 2, y0 + wall, height)))
            else:
                parts.append(_box((x0, y0, 0), (x1, y0 + wall, height)))
    if furniture:
        for i in range(nx):
            for j in range(ny):
                ox, oy = i * pitch + wall, j * pitch + wall
                parts.append(_box((ox + 0.25 * room, oy + 0.6 * room, 0), (ox + 0.25 * room + 1.2, oy + 0.6 * room + 0.8, 0.75)))
                parts.append(_box((ox + room - 0.5, oy + 0.1, 0), (ox + room, oy + 0.5, 1.8)))
    return trimesh.util.concatenate(parts)
