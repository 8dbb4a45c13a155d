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

from panosuncg._lazy import lazy_exports

__all__ = [
    "FrameRenderer", "MODALITIES", "RenderSettings", "faces_to_strip", "get_renderer",
    "render_frames", "render_trajectory", "strip_to_faces", "write_frame",
]
__getattr__, __dir__ = lazy_exports(globals(), {
    "renderer": ("FrameRenderer", "RenderSettings", "MODALITIES", "write_frame", "strip_to_faces", "faces_to_strip"),
    "trajectory": ("get_renderer", "render_frames", "render_trajectory"),
})
