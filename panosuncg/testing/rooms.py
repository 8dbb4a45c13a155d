"""Analytic box rooms, independent of the scene generator (world z up, metres).

- :func:`box_rooms`: a grid of rooms with door gaps and furniture as one trimesh, only
  triangles like an imported mesh (floor top at z = 0), for the trajectory planner;
- :func:`closed_room`: one closed room with thick walls (and a bed), as one trimesh, for
  the scene importer;
- :func:`box_room`: one closed 6 x 4 x 2.8 m room with three labelled boxes and a ceiling
  light, as labelled meshes; :func:`box_room_mitsuba`: the same as a Mitsuba scene dict
  (flat colours);
- :func:`textured_box_room`: a room of the same size whose surfaces carry random-colour
  block textures (so photometric warps are informative), as a Mitsuba scene dict and a
  glTF-ready trimesh scene (the rendered datasets of :mod:`panosuncg.testing.datasets`).

Shape keys follow the scenes stage's ``obj{instance:05d}_{semantic:03d}_{k}``.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
import trimesh

from panosuncg.render.mesh import trimesh_to_mitsuba
from panosuncg.scenes.shapekeys import parse_shape_key, shape_labels

ROOM = (6.0, 4.0, 2.8)  # the box rooms' default inside size (x, y, z), metres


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


def closed_room(w: float = 4.0, d: float = 3.0, h: float = 2.5, x0: float = 0.0, bed: bool = True) -> trimesh.Trimesh:
    """A closed box room as one trimesh, like a scanned or modelled room a user imports.

    ``w`` x ``d`` x ``h`` metres inside (x from ``x0``, y from 0, floor at z = 0, z up),
    walls, floor and ceiling 0.1 m thick; with ``bed``, a 0.8 x 1.8 x 0.5 m box in a corner.
    """
    from panosuncg.scenes.geom import box

    t = 0.1
    parts = [box((x0 - t, -t, -t), (x0 + w + t, d + t, 0)), box((x0 - t, -t, h), (x0 + w + t, d + t, h + t)),
             box((x0 - t, -t, 0), (x0, d + t, h)), box((x0 + w, -t, 0), (x0 + w + t, d + t, h)),
             box((x0, -t, 0), (x0 + w, 0, h)), box((x0, d, 0), (x0 + w, d + t, h))]
    if bed:
        parts.append(box((x0 + 0.1, 0.1, 0), (x0 + 0.9, 1.9, 0.5)))
    return trimesh.util.concatenate([trimesh.Trimesh(*p) for p in parts])


def box_room(size=ROOM) -> tuple[dict, trimesh.Trimesh]:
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


def box_room_mitsuba(mi: ModuleType, size=ROOM) -> tuple[dict, dict[str, tuple[int, int]], trimesh.Trimesh]:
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


def _block_texture(rng: np.random.Generator, blocks: int = 12, px: int = 8) -> np.ndarray:
    """Random-colour square blocks, float32 [blocks*px, blocks*px, 3] reflectance."""
    b = rng.uniform(0.1, 0.9, (blocks, blocks, 3)).astype(np.float32)
    return np.repeat(np.repeat(b, px, 0), px, 1)


def _rectangle(mi, c0, c1, c3):
    """to_world of Mitsuba's rectangle ([-1, 1]^2, normal +z) onto the parallelogram c0, c1, c3."""
    c0, c1, c3 = (np.asarray(c, float) for c in (c0, c1, c3))
    a, b = (c1 - c0) / 2, (c3 - c0) / 2
    n = np.cross(a, b)
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = a, b, n / np.linalg.norm(n), c0 + a + b
    return mi.ScalarTransform4f(M.tolist())


def textured_box_room(mi: ModuleType, seed: int) -> tuple[dict, dict[str, tuple[int, int]], trimesh.Scene]:
    """A :data:`ROOM`-sized box room with random block textures (drawn from ``seed``).

    Floor, ceiling and four walls (Mitsuba rectangles, facing in), three boxes along the long
    walls clear of y ~ 2 and a 0.6 m ceiling light, all linear-RGB ``bitmap`` reflectances.

    Returns:
        ``(scene_dict, shape_labels, glb)``: the ``mi.load_dict`` dict without sensor or
        integrator, ``{key: (semantic, instance)}``, and the same geometry as a
        ``trimesh.Scene`` in glTF's y-up frame.
    """
    rng = np.random.default_rng(seed)
    sx, sy, sz = ROOM

    def bsdf():
        return {"type": "diffuse", "reflectance": {"type": "bitmap", "bitmap": mi.Bitmap(_block_texture(rng)), "raw": True}}

    d: dict = {"type": "scene"}
    labels: dict[str, tuple[int, int]] = {}
    surfaces = [  # (key, semantic, corners c0, c1, c3 with the normal facing into the room)
        ("obj00001_002_0", 2, (0, 0, 0), (sx, 0, 0), (0, sy, 0)),
        ("obj00002_003_0", 3, (0, 0, sz), (0, sy, sz), (sx, 0, sz)),
        ("obj00003_001_0", 1, (0, 0, 0), (0, 0, sz), (sx, 0, 0)),
        ("obj00003_001_1", 1, (sx, 0, 0), (sx, 0, sz), (sx, sy, 0)),
        ("obj00003_001_2", 1, (sx, sy, 0), (sx, sy, sz), (0, sy, 0)),
        ("obj00003_001_3", 1, (0, sy, 0), (0, sy, sz), (0, 0, 0)),
    ]
    meshes = []
    for key, sem, c0, c1, c3 in surfaces:
        d[key] = {"type": "rectangle", "to_world": _rectangle(mi, c0, c1, c3), "bsdf": bsdf()}
        labels[key] = (sem, int(key[3:8]))
        c0, c1, c3 = (np.asarray(c, float) for c in (c0, c1, c3))
        meshes.append(trimesh.Trimesh([c0, c1, c1 + c3 - c0, c3], [[0, 1, 2], [0, 2, 3]]))
    for i in range(3):  # boxes along the long walls, clear of the camera paths (y ~ 2)
        ext = rng.uniform([0.4, 0.4, 0.4], [1.0, 0.7, 1.6])
        y = ext[1] / 2 + 0.05 if i % 2 == 0 else sy - ext[1] / 2 - 0.05
        centre = np.array([1.0 + 2.0 * i + rng.uniform(-0.3, 0.3), y, ext[2] / 2])
        key = f"obj{10 + i:05d}_024_0"
        d[key] = {"type": "cube", "to_world": mi.ScalarTransform4f().translate(centre.tolist()).scale((ext / 2).tolist()), "bsdf": bsdf()}
        labels[key] = (24, 10 + i)
        meshes.append(trimesh.creation.box(extents=ext, transform=trimesh.transformations.translation_matrix(centre)))
    key = "obj00020_006_0"
    lamp = [(sx / 2 - 0.3, sy / 2 - 0.3, sz - 0.01), (sx / 2 - 0.3, sy / 2 + 0.3, sz - 0.01), (sx / 2 + 0.3, sy / 2 - 0.3, sz - 0.01)]
    d[key] = {"type": "rectangle", "to_world": _rectangle(mi, *lamp),
              "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [14.0, 13.0, 12.0]}}}
    labels[key] = (6, 20)
    glb = trimesh.Scene(meshes)
    glb.apply_transform(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], float))  # z-up -> glTF y-up
    return d, labels, glb
