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
