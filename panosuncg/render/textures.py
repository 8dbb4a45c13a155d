"""Mitsuba 3 texture plugin written in Python: emitter radiance sampled by area.

``panosuncg_area_sampled`` wraps another texture (``inner``, a bitmap) and evaluates it
unchanged, but reports itself as not spatially varying. That changes how Mitsuba's
``area`` emitter samples light from it: by surface area (``Shape::sample_direction``)
instead of by texture brightness in UV space (``Texture::sample_position`` followed by
``Mesh::eval_parameterization``). Both are unbiased on paper; measured on our textured
window views, the UV-space path is not:

- it renders 1.2-2.1 % darker than an estimate that never samples emitters (BSDF
  sampling only), which the area-sampled version matches (bench/RESULTS.md, tests);
- ``eval_parameterization`` intersects a second, UV-space scene inside the emitter's
  virtual call, a nested call that ``dr.freeze`` cannot record, so every frame's RGB
  kernel had to be traced again in Python.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

PLUGIN = "panosuncg_area_sampled"


def _make_class(mi: ModuleType) -> type:
    class AreaSampledTexture(mi.Texture):
        """``inner``'s values, sampled by area: ``is_spatially_varying()`` is False."""

        def __init__(self, props):
            super().__init__(props)
            self.inner = props["inner"]

        def eval(self, si, active=True):
            return self.inner.eval(si, active)

        def eval_1(self, si, active=True):
            return self.inner.eval_1(si, active)

        def mean(self):
            return self.inner.mean()

        def is_spatially_varying(self):
            return False

        def traverse(self, callback):
            callback.put("inner", self.inner, mi.ParamFlags.NonDifferentiable)

        def to_string(self):
            return f"AreaSampledTexture[inner={self.inner}]"

    return AreaSampledTexture


_registered: set[str] = set()


def register_textures(mi: ModuleType) -> None:
    """Register panosuncg's texture plugins with Mitsuba (idempotent per variant)."""
    if mi.variant() in _registered:
        return
    cls = _make_class(mi)
    mi.register_texture(PLUGIN, lambda props: cls(props))
    _registered.add(mi.variant())


def area_sampled(mi: ModuleType, inner: dict) -> dict:
    """``mi.load_dict`` entry for emitter radiance ``inner`` (a texture dict) sampled by area."""
    return {"type": PLUGIN, "inner": mi.load_dict(inner)}


def _make_sky_class(mi: ModuleType) -> type:
    import drjit as dr

    from panosuncg.scenes.daylight import sky_radiance

    class SkyPanelTexture(mi.Texture):
        """Radiance of a window's outdoor panel: the sky, skyline and ground of a
        :class:`panosuncg.scenes.daylight.Daylight` in the direction from ``eye`` (a point in
        the room) to the shaded point, so the panel shows what the window frames from there.
        Not spatially varying for Mitsuba, so the ``area`` emitter samples it by area (as
        ``panosuncg_area_sampled``). Made by :func:`sky_panel`, not by name."""

        def __init__(self, props, daylight=None, eye=(0.0, 0.0, 1.5)):
            super().__init__(props)
            self.daylight = daylight
            self.eye = mi.ScalarPoint3f(*(float(x) for x in eye))
            self._tables = [mi.Float(np.ascontiguousarray(daylight.skyline_rgb[:, c], np.float32)) for c in range(3)]
            self._tables.append(mi.Float(np.ascontiguousarray(daylight.skyline, np.float32)))

        def eval(self, si, active=True):
            d = dr.normalize(si.p - self.eye)

            def gather(k, idx):
                return dr.gather(mi.Float, self._tables[k], mi.UInt32(idx), active)

            r, g, b = sky_radiance(self.daylight, d.x, d.y, d.z, dr.exp, dr.sqrt, dr.select, dr.acos, gather, dr.atan2)
            return mi.Color3f(r, g, b)

        def eval_1(self, si, active=True):
            return mi.luminance(self.eval(si, active))

        def mean(self):
            return float(np.mean(self.daylight.ground_rgb)) + self.daylight.sky_scale

        def is_spatially_varying(self):
            return False

        def traverse(self, callback):
            pass

        def to_string(self):
            return f"SkyPanelTexture[eye={self.eye}]"

    return SkyPanelTexture


_sky_classes: dict[str, type] = {}


def sky_panel(mi: ModuleType, daylight, eye) -> object:
    """A ``SkyPanelTexture`` instance (for an ``area`` emitter's ``radiance``) showing
    ``daylight`` as seen from ``eye`` (world metres)."""
    if mi.variant() not in _sky_classes:
        _sky_classes[mi.variant()] = _make_sky_class(mi)
    return _sky_classes[mi.variant()](mi.Properties(), daylight, eye)
