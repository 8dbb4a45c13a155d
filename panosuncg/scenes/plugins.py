"""panosuncg's Mitsuba 3 texture plugins for scene export (:func:`panosuncg.scenes.to_mitsuba`):
``panosuncg_area_sampled`` (an emitter radiance sampled by area) and ``panosuncg_sky`` (a
window's outdoor view), as module-level classes (Mitsuba's own Python plugins' pattern).

The classes subclass the Mitsuba classes of the variant active when this module is first
imported, so import it only once a variant is chosen (importing it chooses the default,
:func:`panosuncg._mitsuba.active`), then call :func:`register`; one variant per process.
:func:`panosuncg.scenes.mitsuba.area_sampled` and :func:`panosuncg.scenes.mitsuba.sky_panel`
do both. Why emitters are sampled by area: docs/design/plugins.md.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from panosuncg._mitsuba import active, require_variant
from panosuncg.scenes.daylight import sky_radiance

mi = active()
import drjit as dr  # noqa: E402 - after the variant (and its libLLVM) is chosen

VARIANT: str = mi.variant()
AREA_SAMPLED = "panosuncg_area_sampled"
__all__ = ["AREA_SAMPLED", "VARIANT", "AreaSampledTexture", "SkyPanelTexture", "register"]


class AreaSampledTexture(mi.Texture):
    """``panosuncg_area_sampled``: the values of ``inner``, reported as not spatially
    varying, so Mitsuba's ``area`` emitter samples the radiance by surface area
    (``Shape::sample_direction``) instead of by texture brightness in UV space (which comes
    out dark on our meshes and cannot be recorded by ``dr.freeze``; docs/design/plugins.md).

    Scene-dict parameters:
        inner (texture, required): the texture evaluated, unchanged (a linear RGB
            ``bitmap`` in panosuncg's scenes).
    """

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


class SkyPanelTexture(mi.Texture):
    """``panosuncg_sky``: the radiance of a window's outdoor panel, the sky, skyline and
    ground of a :class:`panosuncg.scenes.daylight.Daylight` in the direction from ``eye`` to
    the shaded point (linear RGB, the units of the scene's lamps), so the panel shows what
    the window frames from there. Not spatially varying for Mitsuba, so the ``area``
    emitter samples it by area (as ``panosuncg_area_sampled``).

    Not made by name (a ``Daylight`` is no scene-dict value) but by
    :func:`panosuncg.scenes.mitsuba.sky_panel`, with these constructor parameters:

    Args:
        props: ``mi.Properties()`` (no scene-dict parameters are read).
        daylight: the scene's ``Daylight`` (sky model, skyline tables, glass).
        eye: (3,) world point in metres the view is seen from (the room's centre at
            eye height).
    """

    def __init__(self, props, daylight, eye=(0.0, 0.0, 1.5)):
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
        """Nothing to expose: the sky and the eye are fixed for the scene's life."""

    def to_string(self):
        return f"SkyPanelTexture[eye={self.eye}]"


def register(m: ModuleType) -> None:
    """Register ``panosuncg_area_sampled`` with Mitsuba; idempotent.

    Args:
        m: the ``mitsuba`` module, its variant the one this module was imported under.
    Raises:
        PanosuncgError: if the process switched variants since (the classes subclass the
            first variant's Mitsuba classes).
    """
    global _registered
    require_variant(m, VARIANT)
    if not _registered:
        mi.register_texture(AREA_SAMPLED, lambda props: AreaSampledTexture(props))
        _registered = True


_registered = False
