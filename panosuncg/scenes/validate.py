"""Geometry-only checks of a scene: free-space map, reachability, solid intersections.

They look at the meshes alone (not at the generator's own bookkeeping), so tests
and benchmarks can use them to verify what the generator promises.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panosuncg.scenes.classes import CLASS_ID


@dataclass
class FreeSpace:
    """A top-down free-space grid: ``free[i, j]`` is cell (x0 + (j + .5) res, y0 + (i + .5) res).

    ``free`` marks floor cells whose disc of radius ``clearance`` holds no geometry
    in the height band ``z``; ``labels`` are its 8-connected components (0 = not free).
    """

    free: np.ndarray
    labels: np.ndarray
    x0: float
    y0: float
    res: float

    def cell(self, xy) -> tuple[int, int]:
        i = int(np.clip((xy[1] - self.y0) / self.res, 0, self.free.shape[0] - 1))
        j = int(np.clip((xy[0] - self.x0) / self.res, 0, self.free.shape[1] - 1))
        return i, j

    def label_at(self, xy) -> int:
        return int(self.labels[self.cell(xy)])


def free_space_map(scene, res: float = 0.05, clearance: float = 0.35, z: tuple[float, float] = (0.1, 1.9),
                   sections: int = 10) -> FreeSpace:
    """Free space for a body of radius ``clearance`` spanning heights ``z``, from geometry.

    Occupied cells: the outlines of horizontal cross-sections of the mesh at
    ``sections`` heights in ``z`` (walls and furniture sides), plus every surface that a
    vertical ray from ``z[1]`` down meets above ``z[0]`` (table tops, beds). Floor cells
    are where that ray reaches the floor (z < ``z[0]``). Emitters are ignored.
    """
    from scipy.ndimage import distance_transform_edt, label
    from trimesh.intersections import mesh_multiplane

    mesh = scene.mesh()
    lo, hi = mesh.bounds
    x0, y0 = lo[0] - 2 * res, lo[1] - 2 * res
    W = int(np.ceil((hi[0] - x0) / res)) + 2
    H = int(np.ceil((hi[1] - y0) / res)) + 2
    occ = np.zeros((H, W), dtype=bool)
    heights = np.linspace(z[0], z[1], sections)
    segs, _, _ = mesh_multiplane(mesh, plane_origin=[0, 0, 0], plane_normal=[0, 0, 1], heights=heights)
    for s in segs:
        if len(s) == 0:
            continue
        s = np.asarray(s)[:, :, :2]
        n = np.maximum(2, (np.linalg.norm(s[:, 1] - s[:, 0], axis=1) / (res / 2)).astype(int) + 2)
        t = np.concatenate([np.linspace(0, 1, k) for k in n])
        idx = np.repeat(np.arange(len(s)), n)
        p = s[idx, 0] + (s[idx, 1] - s[idx, 0]) * t[:, None]
        occ[((p[:, 1] - y0) / res).astype(int), ((p[:, 0] - x0) / res).astype(int)] = True
    jj, ii = np.meshgrid(np.arange(W), np.arange(H))
    xy = np.column_stack([x0 + (jj.ravel() + 0.5) * res, y0 + (ii.ravel() + 0.5) * res])
    origins = np.column_stack([xy, np.full(len(xy), z[1])])
    locs, idx, _ = mesh.ray.intersects_location(origins, np.tile([0.0, 0.0, -1.0], (len(xy), 1)), multiple_hits=False)
    hit_z = np.full(len(xy), np.nan)
    hit_z[idx] = locs[:, 2]
    floor = (hit_z < z[0]).reshape(H, W)
    occ |= (hit_z >= z[0]).reshape(H, W)
    free = floor & ~occ
    free = distance_transform_edt(free) * res > clearance
    labels, _ = label(free, structure=np.ones((3, 3)))
    return FreeSpace(free, labels, float(x0), float(y0), res)


def unreachable_rooms(scene, fs: FreeSpace | None = None) -> list[int]:
    """Indices of rooms whose free centre is not free or not connected to room 0's."""
    fs = fs or free_space_map(scene)
    labels = [fs.label_at(r.centre) for r in scene.rooms]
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
