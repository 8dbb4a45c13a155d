"""The Scene data model, the procedural generator entry point, and scene.json / scene.glb I/O."""

from __future__ import annotations

import functools
import hashlib
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from panosuncg import __version__
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import atomic_path, read_json, write_json
from panosuncg.scenes.classes import CLASS_ID, CLASS_NAME
from panosuncg.scenes.config import SceneConfig, config_from_dict, load_preset
from panosuncg.scenes.geom import concat
from panosuncg.scenes.materials import Material, MaterialLibrary, Slot, floor_slot, wall_slot
from panosuncg.scenes.model import Door, Room, SceneObject, Window, make_object

GENERATOR = "panosuncg.scenes.procedural"
GENERATOR_VERSION = "3"
DEFAULT_PRESET = "apartment"
# The libraries whose arithmetic shapes a generated scene (RNG, polygons, booleans,
# triangulation, textures): another version of one may give other arrays for a seed.
GEOMETRY_LIBRARIES = ("numpy", "scipy", "shapely", "manifold3d", "trimesh")


@functools.cache
def library_versions() -> dict[str, str]:
    """Installed versions of :data:`GEOMETRY_LIBRARIES` (recorded in scene.json; do not mutate)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in GEOMETRY_LIBRARIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


@dataclass
class Scene:
    """A furnished indoor scene, world frame z up, metres.

    Attributes:
        meta: the scene.json content needed to regenerate it (generator, version, seed, config)
            or, for imported scenes, the source file and its sha256.
        objects: labelled meshes (emitters included, see ``SceneObject.emission``).
        materials: indexed by ``SceneObject.material``.
        rooms, doors, windows: the floor plan (empty for imported scenes without one).
        wall_thickness: metres (None for imported scenes).
    """

    meta: dict
    objects: list[SceneObject]
    materials: list[Material]
    rooms: list[Room] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    windows: list[Window] = field(default_factory=list)
    wall_thickness: float | None = None

    def _selected(self, include_emitters: bool) -> list[SceneObject]:
        return [o for o in self.objects if include_emitters or o.emission is None]

    def mesh(self, include_emitters: bool = False):
        """All geometry as one ``trimesh.Trimesh`` (world, z up, unmerged vertices).

        Per-face labels are in ``mesh.face_attributes["semantic"]`` and
        ``["instance"]`` (int32 [M]), identical to :meth:`face_labels`. Emitters
        (ceiling light quads, window views) are left out unless ``include_emitters``.
        """
        import trimesh

        objs = self._selected(include_emitters)
        offs = np.cumsum([0] + [len(o.vertices) for o in objs[:-1]])
        v = np.concatenate([o.vertices for o in objs]).astype(np.float64)
        f = np.concatenate([o.faces.astype(np.int64) + k for o, k in zip(objs, offs, strict=True)])
        sem, inst = self.face_labels(include_emitters)
        mesh = trimesh.Trimesh(v, f, process=False)
        mesh.face_attributes["semantic"] = sem
        mesh.face_attributes["instance"] = inst
        return mesh

    def face_labels(self, include_emitters: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(semantic int32 [M], instance int32 [M]) per face of :meth:`mesh`."""
        objs = self._selected(include_emitters)
        sem = np.concatenate([np.full(len(o.faces), o.semantic, np.int32) for o in objs])
        inst = np.concatenate([np.full(len(o.faces), o.instance, np.int32) for o in objs])
        return sem, inst

    def floor_polygons(self) -> list:
        """Free floor of each room (inside the walls) as shapely Polygons, world xy."""
        from shapely.geometry import Polygon

        return [Polygon(r.interior) for r in self.rooms]

    def instances(self) -> dict[int, tuple[int, str]]:
        """instance id -> (semantic id, class name)."""
        return {o.instance: (o.semantic, CLASS_NAME[o.semantic]) for o in self.objects}

    def content_hash(self) -> dict[str, str]:
        """sha256 of all vertex/face/uv arrays and of all textures (determinism checks)."""
        g, t = hashlib.sha256(), hashlib.sha256()
        for o in self.objects:
            for a in (o.vertices, o.faces, o.uv):
                g.update(np.ascontiguousarray(a).tobytes())
            g.update(f"{o.name}|{o.semantic}|{o.instance}|{o.material}|{o.emission}".encode())
        for m in self.materials:
            t.update(f"{m.name}|{m.kind}|{m.color}|{m.roughness}|{m.texture_size_m}".encode())
            if m.texture is not None:
                t.update(np.ascontiguousarray(m.texture).tobytes())
        return {"geometry": g.hexdigest(), "textures": t.hexdigest()}

    def summary(self) -> dict:
        """Counts for reports: rooms, floor area, objects per class, triangles."""
        per_class: dict[str, int] = {}
        for inst, (_, name) in self.instances().items():
            del inst
            per_class[name] = per_class.get(name, 0) + 1
        return {
            "rooms": len(self.rooms),
            "room_types": [r.type for r in self.rooms],
            "floor_area_m2": round(sum(r.area for r in self.rooms), 3),
            "objects_per_class": dict(sorted(per_class.items())),
            "triangles": int(sum(len(o.faces) for o in self.objects)),
        }


# ----------------------------------------------------------------------------- generation

def generate_scene(seed: int, config: SceneConfig | None = None) -> Scene:
    """Generate a furnished apartment from ``seed`` (same seed and config -> identical arrays).

    Args:
        seed: any non-negative integer.
        config: generator parameters; default the ``apartment`` preset.
    """
    import shapely

    from panosuncg.scenes import layout
    from panosuncg.scenes.furniture import RoomFurnisher, furnish_room

    if not isinstance(seed, int | np.integer) or seed < 0:
        raise PanosuncgError(f"scene seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    config = config or load_preset(DEFAULT_PRESET)
    plan = layout.generate_plan(np.random.Generator(np.random.PCG64([seed, 0])), config.layout)
    lib = MaterialLibrary(seed, config.materials.texture_px, config.materials.glossy_probability)
    objects: list[SceneObject] = []
    instance = 1

    def add(cls: str, part: str, mesh, slot: str, room_type: str | None = None, emission=None):
        mat = lib.get(slot, room_type)
        objects.append(make_object(f"{cls}#{instance}/{part}", CLASS_ID[cls], instance, mesh,
                                   mat, lib.materials[mat].texture_size_m, emission))

    H = plan.height
    polys = plan.polygons()
    for room, poly in zip(plan.rooms, polys, strict=True):
        add("floor", room.type, layout.floor_mesh(poly, 0.0, up=True), floor_slot(room.index), room.type)
        instance += 1
        add("ceiling", room.type, layout.floor_mesh(poly, H, up=False), Slot.CEILING)
        instance += 1
    for owner, mesh in sorted(layout.split_walls(plan, layout.wall_solid(plan)).items()):
        if owner < 0:
            add("wall", "exterior", mesh, Slot.EXTERIOR)
        else:
            add("wall", plan.rooms[owner].type, mesh, wall_slot(owner), plan.rooms[owner].type)
        instance += 1
    frame_slot = Slot.WHITE_PAINT if np.random.Generator(np.random.PCG64([seed, 4])).random() < 0.5 else Slot.DOOR_WOOD
    for d in plan.doors:
        if d.width > layout.OPEN_WIDTH:  # open plan: a bare opening
            continue
        add("door", "frame", layout.door_frame(plan, d), frame_slot)
        if d.rooms[1] < 0:
            leaf, handles = layout.door_leaf(plan, d)
            add("door", "leaf", leaf, Slot.DOOR_WOOD)
            add("door", "handle", handles, Slot.METAL)
        instance += 1
    # One emitter shape per room for its ceiling panels and one for its window views: few
    # emitters keep Mitsuba's next-event estimation (uniform over emitters) efficient.
    window_rad = config.lighting.window_radiance
    for w in plan.windows:
        frame, sill = layout.window_frame(plan, w)
        add("window", "frame", frame, Slot.WHITE_PAINT)
        add("window", "sill", sill, Slot.WHITE_PAINT)
        instance += 1
    for room in plan.rooms:
        views = [layout.window_view(plan, w) for w in plan.windows if w.room == room.index]
        if views:
            add("outside", "view", concat(views), Slot.OUTSIDE, emission=(window_rad,) * 3)
            instance += 1
    fixtures: dict[int, list] = {}
    for room in plan.rooms:
        rad = config.lighting.ceiling_radiance * _exposure_gain(room, lib, plan)
        lights = layout.ceiling_lights(plan, room, config.lighting.light_area_fraction)
        fixtures[room.index] = [shapely.box(*fx[0][:, 0:2].min(0), *fx[0][:, 0:2].max(0)) for fx, _ in lights]
        add("light", "fixture", concat([fx for fx, _ in lights]), Slot.WHITE_PAINT)
        add("light", "panel", concat([em for _, em in lights]), Slot.LIGHT, emission=(rad, rad * 0.97, rad * 0.9))
        instance += 1
    fc = config.furniture
    for room in plan.rooms:
        f = RoomFurnisher(plan, room, lib, np.random.Generator(np.random.PCG64([seed, 3, room.index])),
                          instance, fc.density, fc.clutter, fc.max_objects_per_room, fixtures[room.index])
        furnish_room(f, len(plan.rooms))
        objects += f.objects
        instance = f.instance
    meta = {"generator": GENERATOR, "version": GENERATOR_VERSION, "package_version": __version__,
            "libraries": dict(library_versions()), "seed": seed, "config": config.model_dump(mode="json")}
    return Scene(meta, objects, lib.materials, plan.rooms, plan.doors, plan.windows, plan.wall_thickness)


def _exposure_gain(room: Room, lib: MaterialLibrary, plan) -> float:
    """Scale of a room's light so rooms of dark and light finishes render alike.

    In a closed diffuse room the light leaving the surfaces goes as rho / (1 - rho) for
    mean albedo rho (interreflections); the gain cancels that relative to rho = 0.55 (a typical room).
    """
    from panosuncg.fileio import srgb8_to_linear

    def albedo(slot: str) -> float:
        m = lib.materials[lib.get(slot, room.type)]
        return float(srgb8_to_linear(np.round(np.asarray(m.color) * 255).astype(np.uint8)).mean())

    perimeter = float(np.sum(np.linalg.norm(np.diff(np.asarray(room.interior + room.interior[:1]), axis=0), axis=1)))
    areas = np.array([room.area, room.area, perimeter * plan.height])
    rho = float(np.dot(areas, [albedo(floor_slot(room.index)), albedo(Slot.CEILING), albedo(wall_slot(room.index))])
                / areas.sum())
    rho = min(max(rho, 0.1), 0.8)
    return float(np.clip(((1 - rho) / rho) / (0.45 / 0.55), 0.5, 2.0))


# ----------------------------------------------------------------------------- files

def scene_json(scene: Scene) -> dict:
    """The scene.json content: ``meta`` plus content hashes and the floor plan (informative)."""
    return {**scene.meta, "hashes": scene.content_hash(), "summary": scene.summary(),
            "plan": {"wall_thickness": scene.wall_thickness, "rooms": [asdict(r) for r in scene.rooms],
                     "doors": [asdict(d) for d in scene.doors], "windows": [asdict(w) for w in scene.windows]}}


def save_scene(scene: Scene, out_dir: str | os.PathLike) -> None:
    """Write ``out_dir/scene.json`` and ``out_dir/scene.glb``, each atomically."""
    from panosuncg.scenes.gltf import write_glb

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_glb(scene, out / "scene.glb")
    write_json(out / "scene.json", scene_json(scene))


def load_scene(scene_dir: str | os.PathLike, verify: bool = True) -> Scene:
    """Regenerate (or re-import) the scene described by ``scene_dir/scene.json``.

    Procedural scenes are regenerated from seed and config and, with ``verify``,
    checked against the recorded content hashes (a mismatch means another numpy or
    platform produced different arrays); imported scenes are read from the folder's own
    scene.glb (checked against its recorded sha256), so the source file is not needed.
    """
    path = Path(scene_dir) / "scene.json"
    meta = read_json(path)
    gen = meta.get("generator")
    if gen == GENERATOR:
        if str(meta.get("version")) != GENERATOR_VERSION:
            raise PanosuncgError(f"scene was made by generator version {meta.get('version')}, this is "
                                 f"{GENERATOR_VERSION}; it cannot be regenerated bit-identically", path)
        if "seed" not in meta or "config" not in meta:
            raise PanosuncgError("scene.json needs 'seed' and 'config'", path)
        scene = generate_scene(int(meta["seed"]), config_from_dict(meta["config"], path))
        if verify and "hashes" in meta and meta["hashes"] != scene.content_hash():
            now = scene.meta["libraries"]
            changed = [f"{k} {v} (now {now.get(k)})" for k, v in meta.get("libraries", {}).items() if now.get(k) != v]
            why = ("it was made with " + ", ".join(changed)) if changed else "another platform or package version?"
            raise PanosuncgError(f"regenerated scene differs from the recorded hashes: {why} "
                                 "(load_scene(..., verify=False) skips this check)", path)
        return scene
    from panosuncg.scenes.importer import IMPORT_GENERATOR, load_imported

    if gen == IMPORT_GENERATOR:
        return load_imported(path.parent, meta, check=verify)
    raise PanosuncgError(f"unknown scene generator {gen!r}", path)


def export_mesh(scene: Scene, path: str | os.PathLike) -> None:
    """Export to .glb/.gltf (with materials and labels), .ply (labels as face properties) or .obj."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext == ".glb":
        from panosuncg.scenes.gltf import write_glb

        write_glb(scene, path)
        return
    if ext not in (".ply", ".obj"):
        raise PanosuncgError(f"unsupported export format {ext!r} (use .glb, .ply or .obj)", path)
    mesh = scene.mesh(include_emitters=True)
    mesh.merge_vertices()
    with atomic_path(path) as tmp:
        if ext == ".ply":
            from trimesh.exchange.ply import export_ply

            tmp.write_bytes(export_ply(mesh, encoding="binary", include_attributes=True))
        else:
            tmp.write_text(_obj_text(scene), encoding="utf-8")


def _obj_text(scene: Scene) -> str:
    """Wavefront OBJ with one group per object (named like the glTF nodes), world z up."""
    lines, base = ["# panosuncg scene, world frame z up, metres"], 1
    for o in scene.objects:
        lines.append(f"o {o.name}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in o.vertices]
        lines += [f"vt {u:.6f} {1 - v:.6f}" for u, v in o.uv]
        lines += [f"f {a}/{a} {b}/{b} {c}/{c}" for a, b, c in (o.faces.astype(np.int64) + base)]
        base += len(o.vertices)
    return "\n".join(lines) + "\n"
