"""The one place a Scene becomes a Mitsuba 3 scene description.

:func:`to_mitsuba` returns the dict for ``mi.load_dict`` without sensor and
integrator: one mesh per SceneObject (built in memory with ``mi.Mesh``), keyed
``obj{instance:05d}_{semantic:03d}_{k}`` (:mod:`panosuncg.scenes.shapekeys` maps a hit
shape's ``id()`` back to labels); two-sided BSDFs with bitmap textures (linear float32,
converted from the sRGB albedo); area emitters for ceiling panels and window views
(textured radiance sampled by area: :func:`area_sampled`, the plugins of
:mod:`panosuncg.scenes.plugins`);
with daylight (:mod:`panosuncg.scenes.daylight`) the window views show the sky seen
from the room's centre (``panosuncg_sky``), the lamps of rooms with windows are dimmed,
and a ``directional`` emitter keyed :data:`SUN` carries the sun (Mitsuba's own
integrators find it blocked by the window views; ``panosuncg_path`` lets it through
them); optionally a dim constant environment for rays that slip past a window view (off by
default: every NEE sample spent on it inside a closed room is wasted).
"""

from __future__ import annotations

import numpy as np

from panosuncg.fileio import srgb8_to_linear
from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.shapekeys import shape_key

ENV_RADIANCE = (0.45, 0.55, 0.7)
SUN = "sun"  # key of the directional sun emitter (see panosuncg.render.integrator)
OUTSIDE = CLASS_ID["outside"]


def _bitmap(mi, img: np.ndarray, scale: float = 1.0):
    return {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(srgb8_to_linear(img) * scale, dtype=np.float32)),
            "raw": True, "filter_type": "bilinear", "wrap_mode": "repeat"}


def _bsdf_dict(mi, m) -> dict:
    refl = _bitmap(mi, m.texture) if m.texture is not None else {"type": "rgb", "value": list(srgb8_to_linear(
        np.round(np.asarray(m.color) * 255).astype(np.uint8)[None])[0])}
    if m.kind == "roughplastic":
        inner = {"type": "roughplastic", "distribution": "ggx", "alpha": float(max(m.roughness, 0.02)),
                 "int_ior": float(getattr(m, "ior", 1.5)), "diffuse_reflectance": refl}
    elif m.kind == "roughconductor":
        inner = {"type": "roughconductor", "material": getattr(m, "conductor", "Al"), "distribution": "ggx",
                 "alpha": float(max(m.roughness, 0.02)), "specular_reflectance": refl}
    elif m.kind == "plastic":
        inner = {"type": "plastic", "diffuse_reflectance": refl}
    else:
        inner = {"type": "diffuse", "reflectance": refl}
    return {"type": "twosided", "bsdf": inner}


def _mesh(mi, name: str, obj, bsdf, emitter=None):
    props = mi.Properties()
    props["bsdf"] = bsdf
    if emitter is not None:
        props["emitter"] = emitter
    mesh = mi.Mesh(name, len(obj.vertices), len(obj.faces), props=props,
                   has_vertex_normals=False, has_vertex_texcoords=True)
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(np.ascontiguousarray(obj.vertices, dtype=np.float32).ravel())
    params["faces"] = mi.UInt32(np.ascontiguousarray(obj.faces, dtype=np.uint32).ravel())
    params["vertex_texcoords"] = mi.Float(np.ascontiguousarray(obj.uv, dtype=np.float32).ravel())
    params.update()
    return mesh


def to_mitsuba(scene, environment: bool = False) -> dict:
    """Mitsuba scene dict (``{"type": "scene", key: shape, ...}``) for ``mi.load_dict``.

    Args:
        scene: a :class:`panosuncg.scenes.Scene`.
        environment: add the dim constant ``outside_env`` emitter.
    Returns:
        dict with one ``mi.Mesh`` per object (keys from :func:`shape_key`) and, if
        requested, ``"outside_env"``. The renderer adds ``sensor`` and ``integrator``.
    """
    from panosuncg._mitsuba import mitsuba
    from panosuncg.scenes.daylight import lamp_scales, scene_daylight

    mi = mitsuba()
    out: dict = {"type": "scene"}
    daylight = scene_daylight(scene)
    lit_rooms = {w.room for w in scene.windows}
    windowed, windowless = lamp_scales(scene)
    bsdfs: dict[int, object] = {}
    black = None
    counters: dict[int, int] = {}
    for obj in scene.objects:
        k = counters.get(obj.instance, 0)
        counters[obj.instance] = k + 1
        key = shape_key(obj.instance, obj.semantic, k)
        m = scene.materials[obj.material]
        if obj.emission is None:
            if obj.material not in bsdfs:
                bsdfs[obj.material] = mi.load_dict(_bsdf_dict(mi, m))
            out[key] = _mesh(mi, key, obj, bsdfs[obj.material])
            continue
        room = _room_of(scene, obj) if scene.rooms else None
        scale = np.asarray(obj.emission, dtype=np.float32) * (windowed if room in lit_rooms else windowless)
        if daylight is not None and obj.semantic == OUTSIDE:
            r = scene.rooms[room]
            radiance = sky_panel(mi, daylight, (*r.centre, min(1.5, r.ceiling_height / 2)))
        elif m.texture is not None:  # sampled by area: unbiased, and recordable by dr.freeze
            radiance = area_sampled(mi, _bitmap(mi, m.texture, scale=float(scale.mean())))
        else:
            radiance = {"type": "rgb", "value": [float(c) for c in scale]}
        emitter = mi.load_dict({"type": "area", "radiance": radiance})
        if black is None:
            black = mi.load_dict({"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}})
        out[key] = _mesh(mi, key, obj, black, emitter)
    if daylight is not None and max(daylight.sun_irradiance) > 0:
        out[SUN] = {"type": "directional", "direction": [float(-x) for x in daylight.sun_direction],
                    "irradiance": {"type": "rgb", "value": [float(c) * daylight.glass for c in daylight.sun_irradiance]}}
    sky = scene.meta.get("environment")  # an imported scene's sky light (``scene import --sky``)
    if environment or sky:
        out["outside_env"] = {"type": "constant", "radiance": {"type": "rgb", "value": list(sky or ENV_RADIANCE)}}
    return out


def area_sampled(mi, inner: dict) -> dict:
    """``mi.load_dict`` entry for emitter radiance ``inner`` (a texture dict) sampled by area
    (``panosuncg_area_sampled``, registered here)."""
    from panosuncg.scenes import plugins

    plugins.register(mi)
    return {"type": plugins.AREA_SAMPLED, "inner": mi.load_dict(inner)}


def sky_panel(mi, daylight, eye):
    """A :class:`panosuncg.scenes.plugins.SkyPanelTexture` (for an ``area`` emitter's
    ``radiance``) showing ``daylight`` as seen from ``eye`` ([3], world metres)."""
    from panosuncg.scenes import plugins

    plugins.register(mi)
    return plugins.SkyPanelTexture(mi.Properties(), daylight, eye)


def _room_of(scene, obj) -> int | None:
    """Index of the room an emitter belongs to: the room of the nearest window for a window
    panel, the room whose floor contains it for a ceiling light (None if none)."""
    c = obj.vertices.mean(axis=0)
    if obj.semantic == OUTSIDE:
        if not scene.windows:
            return None
        centre = obj.vertices[:6, :2].mean(axis=0)  # the first panel's two triangles: its centre
        d = [np.hypot(*(np.asarray(w.center) - centre)) for w in scene.windows]
        return scene.windows[int(np.argmin(d))].room
    from shapely import Point, Polygon

    for r in scene.rooms:
        if Polygon(r.interior).buffer(0.05).contains(Point(c[0], c[1])):
            return r.index
    return None
