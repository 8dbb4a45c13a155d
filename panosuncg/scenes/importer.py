"""Import a user's mesh file (glb, gltf, obj, ply, ...) as a :class:`Scene`, and load it back.

Pipeline (each choice is reported through ``log`` and recorded in scene.json ``import``):

1. read the file's parts (:mod:`panosuncg.scenes.meshfile`: OBJ as distributed, MTL
   ``Ke`` and glTF emission, non-finite vertices reported); glTF ``alphaMode MASK``
   materials are cut out as geometry (:func:`_cut_out`);
2. up axis (:mod:`panosuncg.scenes.orient`, or ``up``) and units from the storey height
   (or ``scale``); the file is rotated to the z-up world and scaled to metres;
3. floor: of the large horizontal levels, the one with the most area under a ceiling
   1.8-10 m above it (or ``floor_height``); it is moved to z = 0;
4. rooms: connected parts of that floor under a ceiling, rasterised on a 5 cm grid;
5. lights: the file's emitters; ceiling panels only in rooms with none, their radiance
   set from the room's size and albedo so that small and large rooms expose alike.

Labels come from node (or geometry) names: our own ``<class>#<instance>/<part>`` names
exactly, otherwise the first whole word (camelCase and snake_case split) naming a
class or synonym, else 0 (unknown).

An imported scene folder is self-contained: :func:`load_imported` reads its own
``scene.glb`` (checked against the sha256 recorded at import); the source file is kept
only as provenance (name, sha256).
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_json, sha256_file, srgb8_to_linear, write_json
from panosuncg.scenes.classes import CLASS_ID, CLASS_NAME, CLASSES
from panosuncg.scenes.geom import quad
from panosuncg.scenes.materials import Material
from panosuncg.scenes.meshfile import Part, read_parts
from panosuncg.scenes.model import Room, SceneObject
from panosuncg.scenes.orient import (
    UNITS,
    UP_CHOICES,
    Y_UP_FORMATS,
    detect_unit,
    detect_up,
    face_stats,
    rotation,
)

if TYPE_CHECKING:
    from panosuncg.scenes.scene import Scene

IMPORT_GENERATOR = "panosuncg.scenes.import"
IMPORT_VERSION = "2"
OWN_NAME = re.compile(r"^([a-z_]+)#(\d+)/")
# Synonyms tried after the class names; a class name anywhere in a node name wins over these.
SYNONYMS = {"couch": "sofa", "armchair": "chair", "stool": "chair", "bookcase": "bookshelf", "shelf": "bookshelf",
            "shelves": "bookshelf", "television": "tv", "fridge": "refrigerator", "closet": "wardrobe",
            "dresser": "cabinet", "cupboard": "cabinet", "drawer": "cabinet", "screen": "monitor", "carpet": "rug",
            "mat": "rug", "painting": "picture", "frame": "picture", "poster": "picture", "flower": "plant",
            "tree": "plant", "foliage": "plant", "crate": "box", "carton": "box", "basin": "sink", "tub": "bathtub",
            "bath": "bathtub", "worktop": "counter", "kitchen": "counter", "curtain": "window", "glass": "window",
            "ceil": "ceiling", "ground": "floor", "walls": "wall", "lamp": "lamp", "light": "light"}
FLOOR_MIN_AREA = 1.0      # m^2 of horizontal faces at one level
ENCLOSED_FRACTION = 0.5   # of floor samples that must see a ceiling above
CEILING_RANGE = (1.8, 10.0)
CELL = 0.05               # room raster, metres
# Lights are set so that the light leaving the surfaces, rho * B with the radiosity of a closed
# diffuse room B = pi L A_panel / (A_surfaces (1 - rho)), is that of a well exposed room.
TARGET_REFLECTED = 0.8
PANEL = 0.6
MAX_TRIANGLES = 5_000_000  # 1M took 0.7 GB and 6 s of CPU (bench/results/import_1m.amd-epyc-2c-avx2.json)
SKY_RADIANCE = (0.9, 1.0, 1.15)


def _words(name: str) -> list[str]:
    """Lower-case words of a node name: camelCase, snake_case, digits and punctuation split."""
    s = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    s = re.sub(r"([A-Z]+)([A-Z][a-z])", r"\1 \2", s)
    return [w for w in re.split(r"[^a-z]+", s.lower()) if w]


def label_from_name(name: str) -> tuple[int, int | None]:
    """(semantic id, instance id or None) for a node name (see the module docstring)."""
    m = OWN_NAME.match(name)
    if m and m.group(1) in CLASS_ID:
        return CLASS_ID[m.group(1)], int(m.group(2))
    words = _words(name)
    classes = {n for _, n in CLASSES[1:]}
    for table in (classes, SYNONYMS):
        for w in words:
            for cand in (w, w[:-1] if w.endswith("s") else None, w[:-2] if w.endswith("es") else None):
                if cand and cand in table:
                    return CLASS_ID[cand if table is classes else SYNONYMS[cand]], None
    return 0, None


def _say(log: Callable[[str], None] | None, msg: str, notes: list[str]) -> None:
    notes.append(msg)
    if log is not None:
        log(msg)


def import_mesh(path: str | os.PathLike, up: str = "auto", scale: float | None = None,
                floor_height: float | None = None, light_strength: float = 1.0, sky: float = 0.0,
                exposure: str = "auto", log: Callable[[str], None] | None = None) -> Scene:
    """Load a mesh file as a Scene usable by trajectories and rendering.

    Args:
        path: any format trimesh loads (glb/gltf/obj/ply/...).
        up: "auto" (detected) or the file's up direction "x", "y", "z", "-x", "-y", "-z".
        scale: metres per file unit; None detects mm/cm/m from the storey height.
        floor_height: height of the floor in the file's frame (after ``up`` and ``scale``,
            metres) instead of choosing it.
        light_strength: multiplies every emitter's radiance, the file's and the added ones.
        sky: radiance of a constant environment light (0: none), for open scenes.
        exposure: "auto" scales the file's lights (all by one factor) to the brightness of a
            procedural room; "file" keeps their radiance as given (MTL Ke, glTF emission).
        log: receives one line per choice made and per stage (progress).
    Raises:
        PanosuncgError: unreadable file, implausible axis or units, no usable floor,
            or no enclosed space; the message names the file and what to change.
    """
    from panosuncg.scenes.scene import Scene

    path = Path(path)
    if not path.is_file():
        raise PanosuncgError("file not found", path)
    if up not in UP_CHOICES:
        raise PanosuncgError(f"up must be one of {', '.join(UP_CHOICES)}, got {up!r}")
    if scale is not None and not scale > 0:
        raise PanosuncgError(f"scale must be positive, got {scale}")
    if exposure not in ("auto", "file"):
        raise PanosuncgError(f"exposure must be 'auto' or 'file', got {exposure!r}")
    if not light_strength > 0 or not sky >= 0:
        raise PanosuncgError("light strength must be positive and sky radiance non-negative")
    notes: list[str] = []
    t0 = time.perf_counter()
    parts = read_parts(path, lambda m: _say(log, f"warning: {m}", notes))
    cut = [k for k, p in enumerate(parts) if p.texture is not None and p.texture.shape[2] == 4]
    for k in cut:
        before = len(parts[k].faces)
        parts[k] = _cut_out(parts[k])
        _say(log, f"alpha cut-out (glTF alphaMode MASK) of {parts[k].name!r}: {before} triangles split at texel "
                  f"size, {len(parts[k].faces)} opaque ones kept", notes)
    parts = [p for p in parts if len(p.faces)]
    if not parts:
        raise PanosuncgError("no opaque triangles in file (every alpha cut-out is fully transparent)", path)
    n_tri = sum(len(p.faces) for p in parts)
    if n_tri > MAX_TRIANGLES:
        raise PanosuncgError(f"{n_tri:,} triangles exceed the import limit of {MAX_TRIANGLES:,} "
                             "(about 0.7 GB and 6 s of CPU per million); decimate the mesh first (e.g. Blender's Decimate "
                             "modifier, or MeshLab's Quadric Edge Collapse)", path)
    _say(log, f"read {n_tri:,} triangles in {len(parts)} parts ({time.perf_counter() - t0:.1f} s)", notes)

    # -- up axis and units, from the geometry in the file's frame
    stats = [face_stats(p.vertices, p.faces) for p in parts]
    cent, normal, area = (np.concatenate(x) for x in zip(*stats, strict=True))
    prior = "y" if path.suffix.lower() in Y_UP_FORMATS else "z"
    rep = detect_up(cent, normal, area, prior)
    if up == "auto":
        chosen = rep.up
        if rep.ambiguous:
            _say(log, f"warning: the up axis is ambiguous ({rep.describe()}); chose {chosen} ({path.suffix or 'this'} "
                      f"files are usually {prior} up); check it with `scene preview` or pass --up", notes)
        _say(log, f"up axis: {chosen} (detected; {rep.describe()}; --up overrides)", notes)
    else:
        chosen = up
        ax = up[-1]  # a different axis, or the same one upside down (furniture tops nearer the "ceiling")
        if (ax != rep.up[-1] and not rep.ambiguous) or (up != rep.up and rep.content_at[ax] not in (0.5,)
                                                         and abs(rep.content_at[ax] - 0.5) > 0.15):
            _say(log, f"warning: --up {up} looks implausible: {rep.describe()}; the geometry suggests "
                      f"--up {rep.up} (or --up auto)", notes)
        _say(log, f"up axis: {chosen} (given)", notes)
    storey = rep.storey[chosen[-1]]
    if scale is not None:
        uname, trials = "given", [(scale, "given")]
    else:
        unit = detect_unit(storey)
        trials = [unit] if unit else []
        trials += [(s_, n_) for s_, n_, *_ in UNITS if (s_, n_) not in trials]
    # -- units and floor: the detected unit first; another one if no floor is enclosed with it
    cent0, normal = cent, normal @ rotation(chosen).T
    mesh = _trimesh(parts)
    v0 = mesh.vertices @ rotation(chosen).T
    first_error = None
    k = 0
    for k, (scale, uname) in enumerate(trials):  # noqa: B007 - k is used after the loop
        mesh.vertices = v0 * scale
        cent, a_ = cent0 @ rotation(chosen).T * scale, area * scale * scale
        try:
            rays = _UpRays(mesh, normal)
            z0, floor_msg = _choose_floor(mesh, rays, cent, normal, a_, floor_height, path, chosen)
        except PanosuncgError as exc:
            first_error = first_error or exc
            if uname == "given" or floor_height is not None:
                raise
            continue
        break
    else:
        raise first_error
    area = a_
    if uname == "given":
        _say(log, f"units: {scale:g} m per file unit (given)", notes)
    elif k == 0:
        _say(log, f"units: {uname} (storey height {storey:.4g} file units = {storey * scale:.2f} m; "
                  "--scale overrides)", notes)
    else:
        _say(log, f"warning: storey height {storey:.4g} file units suggested another unit, but only with {uname} "
                  f"is a floor enclosed; using {uname} (--scale overrides)", notes)
    _say(log, floor_msg, notes)
    shift = np.array([0.0, 0.0, z0])
    mesh.vertices = mesh.vertices - shift
    rays.dz = z0
    for p, (lo, hi) in zip(parts, _spans(parts), strict=True):
        p.vertices = mesh.vertices[lo:hi]
    cent = cent - shift

    scene = Scene({}, *_objects(parts))
    t1 = time.perf_counter()
    scene.rooms = _rooms(mesh, rays, cent, normal, area, path, z0)
    _say(log, f"rooms: {len(scene.rooms)} ({', '.join(f'{r.area:.1f} m2, ceiling {r.ceiling_height:.2f} m' for r in scene.rooms)}; "
              f"{time.perf_counter() - t1:.1f} s)", notes)
    if exposure == "auto":
        gain = _expose(scene)
        if gain is not None:
            _say(log, f"exposure: the file's lights scaled by {gain:.3g} to a room's usual brightness "
                      "(--exposure file keeps them)", notes)
    for o in scene.objects:
        if o.emission is not None:
            o.emission = tuple(c * light_strength for c in o.emission)
    added = _add_lights(scene, rays, light_strength)
    own = sum(o.emission is not None for o in scene.objects) - added
    _say(log, f"lights: {own} emitting parts from the file, {added} panels added"
              + (f", sky radiance {sky:g}" if sky else ""), notes)
    scene.meta = {"generator": IMPORT_GENERATOR, "version": IMPORT_VERSION,
                  "source": {"name": path.name, "path": str(path.resolve()), "sha256": sha256_file(path)},
                  "params": {"up": up, "scale": None if uname != "given" else scale, "floor_height": floor_height,
                             "light_strength": light_strength, "sky": sky, "exposure": exposure},
                  "import": {"up": chosen, "scale": scale, "unit": uname, "floor_height": z0, "notes": notes}}
    if sky:
        scene.meta["environment"] = [float(c) * sky for c in SKY_RADIANCE]
    return scene


CUT_OUT_MAX_TRIANGLES = 1_000_000  # per part, after splitting


def _cut_out(p: Part) -> Part:
    """The part with its transparent texels removed as geometry (alpha cut-out).

    Triangles are split in four (repeatedly, until a piece spans about one texel or the part
    would exceed :data:`CUT_OUT_MAX_TRIANGLES`); pieces whose centre samples alpha 0 are
    dropped. Depth, labels and RGB then all see the same cut-out shape. The texture keeps RGB.
    """
    tex = p.texture
    h, w = tex.shape[:2]
    x = np.concatenate([p.vertices[p.faces], p.uv[p.faces]], axis=2)  # [M, 3, 5]: xyz, uv
    span = np.abs(x[:, :, 3:] - np.roll(x[:, :, 3:], 1, axis=1)).max(axis=(1, 2)) * max(h, w)
    levels = int(np.clip(np.ceil(np.log2(max(float(span.max()), 1.0))), 0, 8))
    while levels and len(x) * 4**levels > CUT_OUT_MAX_TRIANGLES:
        levels -= 1
    for _ in range(levels):
        a, b, c = x[:, 0], x[:, 1], x[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        x = np.stack([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))], 1).reshape(-1, 3, 5)
    uv = x[:, :, 3:].mean(1)
    col = np.floor(np.mod(uv[:, 0], 1.0) * w).astype(np.int64).clip(0, w - 1)
    row = np.floor(np.mod(uv[:, 1], 1.0) * h).astype(np.int64).clip(0, h - 1)
    x = x[tex[row, col, 3] >= 128]
    m = len(x)
    return Part(p.name, p.geom, x[:, :, :3].reshape(-1, 3), np.arange(3 * m).reshape(m, 3), x[:, :, 3:].reshape(-1, 2),
                p.color, np.ascontiguousarray(tex[..., :3]), p.material_key, p.emission, p.extras)


def _spans(parts: list[Part]) -> list[tuple[int, int]]:
    """(start, end) of each part's vertices in :func:`_trimesh`'s vertex array."""
    ends = np.cumsum([len(p.vertices) for p in parts])
    return [(int(e - len(p.vertices)), int(e)) for p, e in zip(parts, ends, strict=True)]


def _trimesh(parts: list[Part]):
    import trimesh

    offs = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
    v = np.concatenate([p.vertices for p in parts])
    f = np.concatenate([p.faces + k for p, k in zip(parts, offs, strict=True)])
    return trimesh.Trimesh(v, f, process=False, validate=False)


class _UpRays:
    """Vertical (+z) rays against the near-horizontal faces of a mesh, the only ones such a ray
    can meet; one Embree scene, built once. ``dz`` is added to the origins (the floor shift)."""

    def __init__(self, mesh, normal: np.ndarray):
        import trimesh

        keep = np.abs(normal[:, 2]) > 0.3
        self.down = normal[keep, 2] < 0
        self.mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False, validate=False)
        self.dz = 0.0

    def up(self, origins: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance to the first face above each origin (inf: none), that face faces down)."""
        o = origins + np.array([0.0, 0.0, self.dz])
        d, facing = np.full(len(o), np.inf), np.zeros(len(o), bool)
        if len(o) and len(self.down):
            locs, idx, tri = self.mesh.ray.intersects_location(o, np.tile([0.0, 0.0, 1.0], (len(o), 1)),
                                                               multiple_hits=False)
            d[idx], facing[idx] = locs[:, 2] - o[idx, 2], self.down[tri]
        return d, facing


def _sample_points(mesh, area, sel, k, rng) -> np.ndarray:
    """``k`` random points [k, 3] on the faces ``sel`` of ``mesh``, uniform by area."""
    idx = np.nonzero(sel)[0]
    f = rng.choice(idx, size=k, replace=True, p=area[idx] / area[idx].sum())
    t = mesh.vertices[mesh.faces[f]]
    w = rng.random((k, 2))
    flip = w.sum(1) > 1
    w[flip] = 1 - w[flip]
    return t[:, 0] + w[:, :1] * (t[:, 1] - t[:, 0]) + w[:, 1:] * (t[:, 2] - t[:, 0])


def _coverage(rays: _UpRays, pts: np.ndarray) -> np.ndarray:
    """Distance from each floor point (5 cm above it) up to the first geometry facing down at it.

    A point under a wall or inside furniture sees the top of that solid from inside (facing
    up): inf. Where the file's normals are unreliable (few hits face the ray), any hit counts.
    """
    d, facing = rays.up(pts + np.array([0.0, 0.0, 0.05]))
    hit = np.isfinite(d)
    if hit.any() and facing[hit].mean() >= 0.3:
        d = np.where(facing, d, np.inf)
    return d + 0.05


def _choose_floor(mesh, rays, cent, normal, area, floor_height, path, up) -> tuple[float, str]:
    """(height (world z, metres, before the shift) of the floor, a line saying why); see the module docstring."""
    horiz = np.abs(normal[:, 2]) > 0.9
    rng = np.random.Generator(np.random.PCG64(0))
    if floor_height is not None:
        z0 = float(floor_height)
        sel = horiz & (np.abs(cent[:, 2] - z0) < 0.03)
        if area[sel].sum() < FLOOR_MIN_AREA:
            raise PanosuncgError(f"--floor-height {z0:g}: only {area[sel].sum():.2f} m2 of horizontal faces at "
                                 f"that height (need {FLOOR_MIN_AREA} m2)", path)
        return z0, f"floor: z = {z0:.3f} m in the file's frame (given)"
    bins = np.round(cent[horiz, 2] / 0.02).astype(np.int64)
    if len(bins) == 0:
        raise PanosuncgError(f"no usable floor: no horizontal faces with up axis {up} (try another --up)", path)
    levels, inv = np.unique(bins, return_inverse=True)
    acc = np.bincount(inv, weights=area[horiz])
    cand = [i for i in np.argsort(-acc, kind="stable")[:8] if acc[i] >= FLOOR_MIN_AREA]
    if not cand:
        raise PanosuncgError(f"no usable floor: no horizontal surface of at least {FLOOR_MIN_AREA} m2 at one height "
                             f"with up axis {up} (largest {acc.max():.2f} m2; check --up and --scale)", path)
    best, tried = None, []
    for i in cand:
        z = levels[i] * 0.02
        pts = _sample_points(mesh, area, horiz & (np.abs(cent[:, 2] - z) < 0.03), 300, rng)
        h = _coverage(rays, pts)
        frac = float(((h > CEILING_RANGE[0]) & (h < CEILING_RANGE[1])).mean())
        tried.append((z, acc[i], frac))
        if frac >= ENCLOSED_FRACTION and (best is None or acc[i] * frac > best[1] * best[2]):
            best = (z, acc[i], frac)
    if best is None:
        z, a, frac = max(tried, key=lambda t: t[1] * t[2])
        raise PanosuncgError(f"no enclosed space: of the floor candidates, the best (z = {z:.2f} m, {a:.1f} m2) has a "
                             f"ceiling {CEILING_RANGE[0]}-{CEILING_RANGE[1]:g} m above only {100 * frac:.0f}% of it "
                             f"(need {100 * ENCLOSED_FRACTION:.0f}%); with up axis {up}; give --floor-height, "
                             "--up or --scale", path)
    z, a, frac = best
    others = ", ".join(f"z = {t[0]:.2f} m ({t[1]:.1f} m2, {100 * t[2]:.0f}% covered)" for t in tried if t[0] != z)
    return float(z), (f"floor: z = {z:.3f} m in the file's frame, {a:.1f} m2, {100 * frac:.0f}% under a ceiling"
                      + (f"; other levels: {others}" if others else "") + " (--floor-height overrides)")


def _objects(parts: list[Part]) -> tuple[list[SceneObject], list[Material]]:
    """SceneObjects and their Materials; labels from extras or names, new instances numbered after the given."""
    objects: list[SceneObject] = []
    materials: list[Material] = []
    mat_index: dict[int, int] = {}
    used = {inst for p in parts if (inst := label_from_name(p.name)[1]) is not None}
    used |= {p.extras["instance"] for p in parts if isinstance(p.extras.get("instance"), int)}
    next_inst = max(used, default=0) + 1
    for p in parts:
        if isinstance(p.extras.get("semantic"), int) and p.extras["semantic"] in CLASS_NAME:
            sem, inst = p.extras["semantic"], p.extras.get("instance")
        else:
            sem, inst = label_from_name(p.name)
            if sem == 0:
                sem, inst2 = label_from_name(p.geom)
                inst = inst if inst is not None else inst2
        if inst is None:
            inst, next_inst = next_inst, next_inst + 1
        if p.material_key not in mat_index:
            mat_index[p.material_key] = len(materials)
            materials.append(Material(f"m{len(materials):03d}", "diffuse", p.color, p.texture, 0.5, 1.0))
        uv = p.uv if p.uv is not None else np.zeros((len(p.vertices), 2))
        emission = p.extras.get("emission")
        if isinstance(emission, list) and len(emission) == 3:  # our own glTF: already absolute
            emission = tuple(float(c) for c in emission)
        elif p.emission is not None:
            emission = tuple(float(c) for c in p.emission)
        else:
            emission = None
        objects.append(SceneObject(p.name, int(sem), int(inst), p.vertices.astype(np.float32),
                                   p.faces.astype(np.int32), uv.astype(np.float32), mat_index[p.material_key],
                                   emission))
    return objects, materials


def _rooms(mesh, rays, cent, normal, area, path, z0: float) -> list[Room]:
    """Connected parts of the floor (z = 0) that have a ceiling above them, as Rooms."""
    import shapely
    from scipy import ndimage
    from shapely.geometry import Polygon
    from skimage.measure import find_contours

    on = (np.abs(normal[:, 2]) > 0.9) & (np.abs(cent[:, 2]) < 0.03)
    tri = mesh.vertices[mesh.faces[on]][:, :, :2]
    # rasterise the floor triangles: barycentric samples, about four per cell
    n = np.clip(np.ceil(area[on] / CELL**2 * 4).astype(np.int64), 3, 10_000)
    rng = np.random.Generator(np.random.PCG64(1))
    w = rng.random((int(n.sum()), 2))
    flip = w.sum(1) > 1
    w[flip] = 1 - w[flip]
    t = np.repeat(tri, n, axis=0)
    pts = np.concatenate([t[:, 0] + w[:, :1] * (t[:, 1] - t[:, 0]) + w[:, 1:] * (t[:, 2] - t[:, 0]),
                          tri.reshape(-1, 2)])
    lo = pts.min(0) - 2 * CELL
    ij = np.floor((pts - lo) / CELL).astype(np.int64)
    shape = tuple(ij.max(0) + 3)
    grid = np.zeros(shape, bool)
    grid[ij[:, 0], ij[:, 1]] = True
    sq = np.ones((3, 3), bool)
    grid = ndimage.binary_closing(grid, sq, iterations=2) & ndimage.binary_dilation(grid, sq, iterations=2)
    grid = ndimage.binary_opening(grid, sq, iterations=2)
    cells = np.argwhere(grid)
    xy = lo + (cells + 0.5) * CELL
    keep = rng.permutation(len(xy))[:20000]
    h = np.full(len(xy), np.nan)
    h[keep] = _coverage(rays, np.column_stack([xy[keep], np.zeros(len(keep))]))
    covered = np.zeros(shape, bool)
    ok = (h > CEILING_RANGE[0]) & (h < CEILING_RANGE[1])
    covered[cells[ok, 0], cells[ok, 1]] = True
    if len(keep) < len(xy):  # fill the cells between the sampled ones
        covered = ndimage.binary_closing(covered, iterations=3) & grid
    labels, count = ndimage.label(covered)
    rooms = []
    for k in range(1, count + 1):
        mask = labels == k
        if mask.sum() * CELL**2 < 2.0:
            continue
        contour = max(find_contours(np.pad(mask, 1).astype(float), 0.5), key=len)
        poly = Polygon(lo + (contour - 1 + 0.5) * CELL).buffer(0).simplify(CELL)
        if poly.geom_type != "Polygon":
            poly = max(getattr(poly, "geoms", [poly]), key=lambda g: g.area)
        if poly.area < 2.0:
            continue
        poly = shapely.geometry.polygon.orient(poly)
        inside = ok & mask[cells[:, 0], cells[:, 1]]
        height = float(np.median(h[inside])) if inside.any() else float(np.median(h[ok]))
        c = shapely.ops.polylabel(poly, tolerance=0.05)
        ext = [(round(float(x), 4), round(float(y), 4)) for x, y in poly.exterior.coords[:-1]]
        rooms.append(Room(len(rooms), "imported", ext, ext, round(height, 3), (float(c.x), float(c.y)),
                          round(float(poly.area), 3)))
    if not rooms:
        raise PanosuncgError(f"no enclosed space: no part of the floor at z = {z0:.2f} m (file's frame) of at least "
                             f"2 m2 has a ceiling {CEILING_RANGE[0]}-{CEILING_RANGE[1]:g} m above it", path)
    rooms.sort(key=lambda r: -r.area)
    for i, r in enumerate(rooms):
        r.index = i
    return rooms


def _albedo(scene) -> float:
    """Area-weighted mean linear albedo of the non-emitting surfaces, clipped to [0.1, 0.8]."""
    num = den = 0.0
    for o in scene.objects:
        if o.emission is not None:
            continue
        a = _area(o)
        m = scene.materials[o.material]
        rgb = m.texture[..., :3].reshape(-1, 3).mean(0) / 255 if m.texture is not None else np.asarray(m.color)
        rho = float(srgb8_to_linear(np.round(np.clip(rgb, 0, 1) * 255).astype(np.uint8)).mean())
        num, den = num + a * rho, den + a
    return float(np.clip(num / den if den else 0.5, 0.1, 0.8))


def _area(o: SceneObject) -> float:
    t = o.vertices[o.faces].astype(np.float64)
    return float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum() / 2)


def _room_loss(scene, r: Room, rho: float) -> float:
    """Emitted power per unit of the light the room's surfaces reflect: A_surfaces (1 - rho) / rho."""
    from shapely.geometry import Polygon

    return (2 * r.area + Polygon(r.polygon).exterior.length * r.ceiling_height) * (1 - rho) / rho


def _expose(scene) -> float | None:
    """Scale the file's emitters, all by one factor, so the rooms reach :data:`TARGET_REFLECTED`."""
    emitters = [o for o in scene.objects if o.emission is not None]
    if not emitters:
        return None
    power = sum(np.pi * float(np.mean(o.emission)) * _area(o) for o in emitters)
    if power <= 0:
        return None
    rho = _albedo(scene)
    gain = float(np.clip(TARGET_REFLECTED * sum(_room_loss(scene, r, rho) for r in scene.rooms) / power, 1e-3, 1e3))
    for o in emitters:
        o.emission = tuple(float(c) * gain for c in o.emission)
    return gain


def _add_lights(scene, rays: _UpRays, light_strength: float) -> int:
    """Square ceiling panels (0.6 m, ~3 m apart) in rooms with no emitter of their own; returns how many."""
    import shapely
    from shapely.geometry import Polygon

    emit = [o.vertices.astype(np.float64) for o in scene.objects if o.emission is not None]
    emit_xyz = np.concatenate(emit) if emit else np.zeros((0, 3))
    rho = _albedo(scene)
    mat = None
    inst = max(o.instance for o in scene.objects) + 1
    added = 0
    for r in scene.rooms:
        room = Polygon(r.polygon)
        near = shapely.contains_xy(room.buffer(0.05), emit_xyz[:, 0], emit_xyz[:, 1]) if len(emit_xyz) else []
        if np.any(near):
            continue
        poly = room.buffer(-0.5)
        if poly.is_empty:
            poly = room
        x0, y0, x1, y1 = poly.bounds
        gx, gy = np.meshgrid(np.arange(x0 + 1.5, x1, 3.0) if x1 - x0 > 3 else [(x0 + x1) / 2],
                             np.arange(y0 + 1.5, y1, 3.0) if y1 - y0 > 3 else [(y0 + y1) / 2])
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        pts = pts[shapely.contains_xy(poly, pts[:, 0], pts[:, 1])]
        if len(pts) == 0:
            pts = np.array([r.centre])
        h, _ = rays.up(np.column_stack([pts, np.full(len(pts), 1.0)]))
        pts, h = pts[np.isfinite(h)], h[np.isfinite(h)]
        if len(pts) == 0:
            continue
        radiance = TARGET_REFLECTED * _room_loss(scene, r, rho) / (np.pi * len(pts) * PANEL**2) * light_strength
        if mat is None:
            mat = len(scene.materials)
            scene.materials.append(Material("light", "diffuse", (0.9, 0.9, 0.9), None, 0.5, 1.0))
        for (x, y), d in zip(pts, h, strict=True):
            v, f = quad((x - PANEL / 2, y - PANEL / 2, 1.0 + d - 0.02), (0.0, PANEL, 0.0), (PANEL, 0.0, 0.0))
            scene.objects.append(SceneObject(f"light#{inst}/panel", CLASS_ID["light"], inst, v.astype(np.float32),
                                             f.astype(np.int32), np.zeros((4, 2), np.float32), mat,
                                             (float(radiance),) * 3))
            inst += 1
            added += 1
    return added


# ----------------------------------------------------------------------------- folders

def save_imported(scene: Scene, out_dir: str | os.PathLike) -> None:
    """Write an imported scene's folder: scene.glb, and scene.json with the glb's sha256 and the
    content hashes of the scene as :func:`load_imported` reads it back."""
    from panosuncg.scenes.scene import save_scene, scene_json

    out = Path(out_dir)
    save_scene(scene, out)
    again = load_imported(out, {**scene.meta, "plan": {"rooms": [r.__dict__ for r in scene.rooms]}}, check=False)
    write_json(out / "scene.json", {**scene_json(again), "glb_sha256": sha256_file(out / "scene.glb")})


def load_imported(scene_dir: str | os.PathLike, meta: dict | None = None, check: bool = True) -> Scene:
    """The imported scene of a folder, from its own scene.glb (the source file is not needed).

    Raises:
        PanosuncgError: scene.glb missing, or changed since import (sha256 differs).
    """
    from panosuncg.scenes.scene import Scene

    folder = Path(scene_dir)
    meta = read_json(folder / "scene.json") if meta is None else meta
    glb = folder / "scene.glb"
    if not glb.is_file():
        raise PanosuncgError("imported scene has no scene.glb next to its scene.json", folder)
    if check and meta.get("glb_sha256") and sha256_file(glb) != meta["glb_sha256"]:
        raise PanosuncgError("scene.glb differs from the one recorded at import (sha256); re-import the source", glb)
    parts = read_parts(glb, lambda m: None)
    R = rotation("y")
    for p in parts:
        p.vertices = p.vertices @ R.T
    objects, materials = _objects(parts)
    rooms = [Room(**{**r, "polygon": [tuple(q) for q in r["polygon"]], "interior": [tuple(q) for q in r["interior"]],
                     "centre": tuple(r["centre"])}) for r in meta.get("plan", {}).get("rooms", [])]
    keep = ("generator", "version", "source", "sha256", "params", "import", "environment")
    return Scene({k: meta[k] for k in keep if k in meta}, objects, materials, rooms)
