"""Geometry-only checks of a scene: free-space map, reachability, solid intersections.

They look at the meshes alone (not at the generator's own bookkeeping), so tests
and benchmarks can use them to verify what the generator promises.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from panosuncg.scenes.classes import CLASS_ID

if TYPE_CHECKING:  # the model needs trimesh (the full install); importing the scenes part must not
    from panosuncg.scenes.freespace import FreeSpace

__all__ = ["free_space_map", "instance_solids", "intersections", "unreachable_rooms"]


def free_space_map(scene, res: float = 0.05, z: tuple[float, float] = (0.1, 1.9)) -> FreeSpace:
    """Free space of ``scene``'s geometry (emitters ignored) on a ``res`` (m) grid, for a body
    spanning heights ``z`` (m above the floor): the shared model of
    :func:`panosuncg.scenes.freespace.compute_free_space`."""
    from panosuncg.scenes.freespace import compute_free_space

    return compute_free_space(scene.mesh(), cell=res, low=z[0], high=z[1])


def unreachable_rooms(scene, fs: FreeSpace | None = None, clearance: float = 0.35) -> list[int]:
    """Indices of rooms whose free centre is not reachable from room 0's by a body of radius
    ``clearance`` (m): the centre is not free, or not in the same connected free region."""
    fs = fs or free_space_map(scene)
    components = fs.components(clearance)
    labels = [int(components[fs.nearest_cell(r.centre)]) for r in scene.rooms]
    if not labels:
        return []
    ref = labels[0]
    return [r.index for r, lab in zip(scene.rooms, labels, strict=True) if lab == 0 or lab != ref]


def instance_solids(scene, classes: set[int] | None = None) -> dict[int, object]:
    """instance id -> ``manifold3d.Manifold`` of its closed parts (emitters and flat parts skipped).

    Each object is welded, split into connected components, and every watertight
    component becomes a solid; the solids of one instance are unioned. Parts that are
    not closed (floor and ceiling sheets) are left out.
    """
    import manifold3d
    import trimesh

    by_inst: dict[int, list] = {}
    for o in scene.objects:
        if o.emission is not None or (classes is not None and o.semantic not in classes):
            continue
        if o.semantic in (CLASS_ID["floor"], CLASS_ID["ceiling"]):
            continue
        by_inst.setdefault(o.instance, []).append(o)
    out = {}
    for inst, objs in by_inst.items():
        v = np.concatenate([o.vertices for o in objs]).astype(np.float64)
        offs = np.cumsum([0] + [len(o.vertices) for o in objs[:-1]])
        f = np.concatenate([o.faces + k for o, k in zip(objs, offs, strict=True)])
        m = trimesh.Trimesh(v, f, process=True)
        parts = [c for c in m.split(only_watertight=False) if c.is_watertight and c.volume > 0]
        solids = [manifold3d.Manifold(manifold3d.Mesh(np.asarray(c.vertices, np.float32),
                                                      np.asarray(c.faces, np.uint32))) for c in parts]
        if solids:
            out[inst] = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    return out


def intersections(scene, min_volume: float = 1e-6) -> list[tuple[int, int, float]]:
    """(instance a, instance b, overlap volume m^3) for every pair of solids that interpenetrate.

    All walls form one solid (they are one wall mesh, split by facing room).
    """
    wall = CLASS_ID["wall"]
    walls = [o.instance for o in scene.objects if o.semantic == wall]
    solids = instance_solids(scene, None)
    wall_solid = instance_solids(_merged_walls(scene, walls), None)
    for w in walls:
        solids.pop(w, None)
    if wall_solid:
        solids[-1] = next(iter(wall_solid.values()))
    keys = sorted(solids)
    boxes = np.array([np.asarray(solids[k].bounding_box()).reshape(2, 3) for k in keys])
    out = []
    for a in range(len(keys)):
        lo = np.maximum(boxes[a, 0], boxes[a + 1:, 0])
        hi = np.minimum(boxes[a, 1], boxes[a + 1:, 1])
        for b in np.nonzero(np.all(hi > lo, axis=1))[0] + a + 1:
            vol = (solids[keys[a]] ^ solids[keys[b]]).volume()
            if vol > min_volume:
                out.append((keys[a], keys[b], float(vol)))
    return out


def _merged_walls(scene, walls: list[int]):
    """A shallow scene holding only the wall objects under one instance id."""
    from dataclasses import replace

    objs = [replace(o, instance=-1) for o in scene.objects if o.instance in set(walls)]
    return replace(scene, objects=objs)
