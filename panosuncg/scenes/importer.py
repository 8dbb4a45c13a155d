"""Import any trimesh-loadable scene (glb, gltf, obj, ply, ...) as a :class:`Scene`.

Nodes become SceneObjects. Labels come from node (or geometry) names: our own
``<class>#<instance>/<part>`` names exactly, otherwise the first class name or synonym
found in the name ("Chair_02" -> chair), else 0 (unknown). The file is converted to
the z-up world (glTF files are y up), scaled to metres, and shifted so that its floor,
the lowest large upward-facing surface, lies at z = 0. It must enclose space: most
of the floor needs a ceiling above it. Without emissive materials, ceiling lights
are added so that the scene can be rendered.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import sha256_file
from panosuncg.scenes.classes import CLASS_ID, CLASS_NAME, CLASSES
from panosuncg.scenes.geom import quad, world_uv
from panosuncg.scenes.materials import Material
from panosuncg.scenes.model import Room, SceneObject

if TYPE_CHECKING:
    from panosuncg.scenes.scene import Scene

IMPORT_GENERATOR = "panosuncg.scenes.import"
IMPORT_VERSION = "1"
OWN_NAME = re.compile(r"^([a-z_]+)#(\d+)/")
SYNONYMS = {"couch": "sofa", "armchair": "chair", "stool": "chair", "bookcase": "bookshelf", "shelf": "bookshelf",
            "television": "tv", "fridge": "refrigerator", "closet": "wardrobe", "dresser": "cabinet",
            "cupboard": "cabinet", "drawer": "cabinet", "screen": "monitor", "carpet": "rug", "mat": "rug",
            "painting": "picture", "frame": "picture", "poster": "picture", "flower": "plant", "tree": "plant",
            "crate": "box", "carton": "box", "basin": "sink", "tub": "bathtub", "bath": "bathtub",
            "worktop": "counter", "kitchen": "counter", "curtain": "window", "glass": "window",
            "ceil": "ceiling", "ground": "floor"}
FLOOR_MIN_AREA = 1.0      # m^2 of upward faces at one level
ENCLOSED_FRACTION = 0.5   # of floor samples that must see a ceiling above
LIGHT_RADIANCE = 30.0


def label_from_name(name: str) -> tuple[int, int | None]:
    """(semantic id, instance id or None) for a node name."""
    m = OWN_NAME.match(name)
    if m and m.group(1) in CLASS_ID:
        return CLASS_ID[m.group(1)], int(m.group(2))
    low = name.lower()
    words = sorted([(n, n) for _, n in CLASSES[1:]] + list(SYNONYMS.items()), key=lambda kv: -len(kv[0]))
    for word, cls in words:
        if re.search(rf"(^|[^a-z]){re.escape(word)}", low):
            return CLASS_ID[cls], None
    return 0, None


def _material(geom, name: str) -> Material:
    """A Material from a trimesh visual: its texture (if any) or its main colour."""
    vis = geom.visual
    color, tex = (0.7, 0.7, 0.7), None
    mat = getattr(vis, "material", None)
    if mat is not None:
        img = getattr(mat, "baseColorTexture", None) or getattr(mat, "image", None)
        if img is not None and getattr(vis, "uv", None) is not None:
            img = img.convert("RGB")
            if max(img.size) > 512:
                img = img.resize((min(512, img.size[0]), min(512, img.size[1])))
            tex = np.asarray(img, dtype=np.uint8)
        c = getattr(mat, "baseColorFactor", None)
        if c is None:
            c = getattr(mat, "main_color", None)
        if c is not None:
            c = np.asarray(c, dtype=np.float64)[:3]
            color = tuple(float(x) for x in (c / 255.0 if c.max() > 1.0 else c))
    elif getattr(vis, "kind", None) in ("face", "vertex"):
        color = tuple(float(x) for x in np.asarray(vis.main_color, dtype=np.float64)[:3] / 255.0)
    return Material(name, "diffuse", color, tex, 0.5, 1.0)


def _emission(geom, extras: dict) -> tuple[float, float, float] | None:
    """Radiance from our own glTF extras, else from an emissive material (scaled to a ceiling light)."""
    e = extras.get("emission")
    if isinstance(e, list) and len(e) == 3:
        return tuple(float(c) for c in e)
    f = getattr(getattr(geom.visual, "material", None), "emissiveFactor", None)
    if f is not None and np.max(f) > 0.05:
        return tuple(float(c) * LIGHT_RADIANCE for c in np.asarray(f, dtype=np.float64)[:3])
    return None


def _to_world(v: np.ndarray, up: str, scale: float) -> np.ndarray:
    if up == "y":  # glTF (x, y, z) = world (x, z, -y)
        v = np.column_stack([v[:, 0], -v[:, 2], v[:, 1]])
    return v * scale


def import_mesh(path: str | os.PathLike, up: str = "auto", scale: float = 1.0) -> Scene:
    """Load a mesh file as a Scene usable by trajectories and rendering.

    Args:
        path: any format trimesh loads (glb/gltf/obj/ply/...).
        up: "y", "z", or "auto" (y for glb/gltf, z otherwise).
        scale: metres per file unit.
    Raises:
        PanosuncgError: unreadable file, no usable floor, or no enclosed space.
    """
    import trimesh

    from panosuncg.scenes.scene import Scene

    path = Path(path)
    if not path.is_file():
        raise PanosuncgError("file not found", path)
    if up not in ("auto", "y", "z"):
        raise PanosuncgError(f"up must be 'auto', 'y' or 'z', got {up!r}")
    if not scale > 0:
        raise PanosuncgError(f"scale must be positive, got {scale}")
    axis = ("y" if path.suffix.lower() in (".glb", ".gltf") else "z") if up == "auto" else up
    try:
        kwargs = {"split_objects": True} if path.suffix.lower() == ".obj" else {}
        loaded = trimesh.load(str(path), force="scene", **kwargs)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types
        raise PanosuncgError(f"cannot load mesh ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})", path) from None
    objects: list[SceneObject] = []
    materials: list[Material] = []
    mat_index: dict[int, int] = {}
    used = {inst for n in loaded.graph.nodes_geometry if (inst := label_from_name(n)[1]) is not None}
    used |= {g.metadata["instance"] for g in loaded.geometry.values()
             if isinstance(getattr(g, "metadata", {}).get("instance"), int)}
    next_inst = max(used, default=0) + 1
    for node in loaded.graph.nodes_geometry:
        T, gname = loaded.graph[node]
        geom = loaded.geometry[gname]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        extras = geom.metadata or {}
        if isinstance(extras.get("semantic"), int) and extras["semantic"] in CLASS_NAME:
            sem, inst = extras["semantic"], extras.get("instance")
        else:
            sem, inst = label_from_name(node)
            if sem == 0:
                sem, inst2 = label_from_name(gname)
                inst = inst if inst is not None else inst2
        if inst is None:
            inst, next_inst = next_inst, next_inst + 1
        key = id(getattr(geom.visual, "material", None)) or id(geom)
        if key not in mat_index:
            mat_index[key] = len(materials)
            materials.append(_material(geom, f"m{len(materials):03d}"))
        mat = materials[mat_index[key]]
        v = _to_world(trimesh.transform_points(geom.vertices, T), axis, scale)
        f = np.asarray(geom.faces, dtype=np.int64)
        if mat.texture is not None:
            uv = np.asarray(geom.visual.uv, dtype=np.float64).copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # trimesh's v is up, ours (image rows) down
            obj = SceneObject(node, sem, int(inst), v.astype(np.float32), f.astype(np.int32), uv.astype(np.float32),
                              mat_index[key])
        else:
            vv, ff, uv = world_uv(v, f, 1.0)
            obj = SceneObject(node, sem, int(inst), vv, ff, uv, mat_index[key])
        obj.emission = _emission(geom, extras)
        objects.append(obj)
    if not objects:
        raise PanosuncgError("no triangle meshes in file", path)
    z0 = _floor_level(objects, path)
    for o in objects:
        o.vertices = (o.vertices - np.array([0, 0, z0], dtype=np.float32)).astype(np.float32)
    scene = Scene({}, objects, materials)
    rooms = _rooms_and_check(scene, path)
    scene.rooms = rooms
    if not any(o.emission is not None for o in objects):
        _add_lights(scene)
    scene.meta = {"generator": IMPORT_GENERATOR, "version": IMPORT_VERSION, "source": str(path.resolve()),
                  "sha256": sha256_file(path), "params": {"up": up, "scale": scale}}
    return scene


def _up_faces(objects: list[SceneObject]) -> tuple[np.ndarray, np.ndarray]:
    """Centroids [K, 3] and areas [K] of upward-facing triangles."""
    cents, areas = [], []
    for o in objects:
        tri = o.vertices[o.faces].astype(np.float64)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        a = np.linalg.norm(n, axis=1)
        up = (n[:, 2] > 0.9 * a) & (a > 0)
        cents.append(tri[up].mean(1))
        areas.append(a[up] / 2)
    return np.concatenate(cents), np.concatenate(areas)


def _floor_level(objects, path) -> float:
    c, a = _up_faces(objects)
    if len(a):
        bins = np.round(c[:, 2] / 0.02).astype(np.int64)
        levels, inv = np.unique(bins, return_inverse=True)
        area = np.bincount(inv, weights=a)
        ok = np.nonzero(area >= FLOOR_MIN_AREA)[0]
        if len(ok):
            return float(levels[ok[0]] * 0.02)
    raise PanosuncgError(f"no usable floor: no upward-facing surface of at least {FLOOR_MIN_AREA} m^2 at one height", path)


def _rooms_and_check(scene, path) -> list[Room]:
    """Floor regions with a ceiling above them, as Rooms; raises if no space is enclosed."""
    import shapely
    from shapely.geometry import Polygon

    mesh = scene.mesh(include_emitters=True)
    c, a = _up_faces(scene.objects)
    on_floor = np.abs(c[:, 2]) < 0.03
    tris = []
    for o in scene.objects:
        t = o.vertices[o.faces].astype(np.float64)
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        sel = (n[:, 2] > 0.9 * np.linalg.norm(n, axis=1)) & (np.abs(t[:, :, 2].mean(1)) < 0.03)
        tris += [Polygon(x[:, :2]) for x in t[sel] if Polygon(x[:, :2]).area > 1e-9]
    floor = shapely.unary_union(tris).buffer(0.01).buffer(-0.01)
    rng = np.random.Generator(np.random.PCG64(0))
    x0, y0, x1, y1 = floor.bounds
    pts = np.column_stack([rng.uniform(x0, x1, 4000), rng.uniform(y0, y1, 4000)])
    pts = pts[shapely.contains_xy(floor, pts[:, 0], pts[:, 1])][:400]
    if len(pts) == 0 or not on_floor.any():
        raise PanosuncgError("no usable floor", path)
    origins = np.column_stack([pts, np.full(len(pts), 0.05)])
    hit = _ray_hits(mesh, origins, np.tile([0.0, 0.0, 1.0], (len(pts), 1)))
    covered = (hit > 1.8) & (hit < 10.0)
    if covered.mean() < ENCLOSED_FRACTION:
        raise PanosuncgError(f"no enclosed space: only {100 * covered.mean():.0f}% of the floor has a ceiling "
                             "1.8-10 m above it", path)
    rooms = []
    for k, poly in enumerate(sorted(getattr(floor, "geoms", [floor]), key=lambda p: -p.area)):
        if poly.area < 2.0:
            continue
        inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1]) & covered
        height = float(np.median(hit[inside])) if inside.any() else float(np.median(hit[covered]))
        centre = shapely.ops.polylabel(poly, tolerance=0.05)
        ext = [tuple(map(float, q)) for q in poly.exterior.coords[:-1]]
        rooms.append(Room(k, "imported", ext, ext, round(height + 0.05, 3), (centre.x, centre.y), float(poly.area)))
    return rooms


def _ray_hits(mesh, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Distance to the first hit along each ray (inf if none)."""
    locs, idx, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    d = np.full(len(origins), np.inf)
    if len(idx):
        d[idx] = np.linalg.norm(locs - origins[idx], axis=1)
    return d


def _add_lights(scene) -> None:
    """Square ceiling panels (0.6 m) every ~3 m over each room."""
    import shapely

    mat = len(scene.materials)
    scene.materials.append(Material("light", "diffuse", (0.9, 0.9, 0.9), None, 0.5, 1.0))
    inst = max(o.instance for o in scene.objects) + 1
    mesh = scene.mesh()
    for r in scene.rooms:
        from shapely.geometry import Polygon

        poly = Polygon(r.polygon).buffer(-0.5)
        if poly.is_empty:
            poly = Polygon(r.polygon)
        x0, y0, x1, y1 = poly.bounds
        gx, gy = np.meshgrid(np.arange(x0 + 1.5, x1, 3.0) if x1 - x0 > 3 else [(x0 + x1) / 2],
                             np.arange(y0 + 1.5, y1, 3.0) if y1 - y0 > 3 else [(y0 + y1) / 2])
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        pts = pts[shapely.contains_xy(poly, pts[:, 0], pts[:, 1])]
        if len(pts) == 0:
            pts = np.array([r.centre])
        up = _ray_hits(mesh, np.column_stack([pts, np.full(len(pts), 1.0)]), np.tile([0.0, 0.0, 1.0], (len(pts), 1)))
        for (x, y), h in zip(pts, up, strict=True):
            if not np.isfinite(h):
                continue
            z = 1.0 + h - 0.02
            v, f = quad((x - 0.3, y - 0.3, z), (0.0, 0.6, 0.0), (0.6, 0.0, 0.0))
            vv, ff, uv = world_uv(v, f, 1.0)
            scene.objects.append(SceneObject(f"light#{inst}/panel", CLASS_ID["light"], inst, vv, ff, uv, mat,
                                             (LIGHT_RADIANCE,) * 3))
            inst += 1


def reimport(meta: dict, where: str | os.PathLike) -> Scene:
    """Re-import the source recorded in an imported scene's scene.json, after checking its sha256."""
    src = Path(meta.get("source", ""))
    if not src.is_file():
        raise PanosuncgError(f"imported scene's source {str(src)!r} is missing", where)
    if sha256_file(src) != meta.get("sha256"):
        raise PanosuncgError(f"imported scene's source {str(src)!r} has changed (sha256 differs)", where)
    params = meta.get("params", {})
    return import_mesh(src, up=params.get("up", "auto"), scale=float(params.get("scale", 1.0)))
