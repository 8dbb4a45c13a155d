"""The rendering stage: a Mitsuba scene and a camera pose -> arrays (SPEC section 4).

- :mod:`~panosuncg.render.renderer`: :class:`FrameRenderer` and :class:`RenderSettings`
  (RGB, depth, normals, labels of one frame), frame file writing;
- :mod:`~panosuncg.render.trajectory`: the frames of one trajectory (``panosuncg render``);
- :mod:`~panosuncg.render.plugins`: the Mitsuba plugins (``panosuncg_pano`` sensor,
  ``panosuncg_path`` integrator), registered once the variant is set; what they run is in
  :mod:`~panosuncg.render.sensors` and :mod:`~panosuncg.render.integrator`;
  :mod:`~panosuncg.render.mesh`, :mod:`~panosuncg.render.surfaces`: meshes and the
  ray-surface table.

Names are loaded on first use, so importing the package does not load Mitsuba.
"""

from __future__ import annotations

import importlib

_WHERE = {
    "FrameRenderer": "renderer",
    "RenderSettings": "renderer",
    "MODALITIES": "renderer",
    "write_frame": "renderer",
    "strip_to_faces": "renderer",
    "faces_to_strip": "renderer",
    "get_renderer": "trajectory",
    "render_frames": "trajectory",
    "render_trajectory": "trajectory",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
