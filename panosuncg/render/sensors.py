"""Mitsuba 3 sensor plugins written in Python: equirectangular and cubemap cameras.

One plugin, ``panosuncg_pano``, with ``mode = "equirect"`` (SPEC section 2) or
``mode = "cubemap"`` (SPEC section 3). Its local frame IS the OpenCV camera frame of
SPEC section 1 (x right, y down, z forward), so a pose ``T_wc`` from ``poses.txt`` is
the sensor's camera-to-world transform unchanged (:func:`sensor_to_world`).

The film position sample ``p`` in [0, 1)^2 maps to a direction by the SPEC formulas
with pixel (u, v) covering ``[u/W, (u+1)/W)``: the film's jittered samples give
sub-pixel jitter for RGB, and ``p = (u + 0.5)/W`` gives exactly the pixel-centre ray
(used by the geometry passes, :meth:`panosuncg.render.renderer.FrameRenderer.geometry`). The cubemap film is
``6w x w``: faces side by side in the paper's order (back, down, front, left, right, up).

The pose lives in an opaque Dr.Jit variable (``set_pose``), so moving the camera between
frames reuses the compiled kernels instead of recompiling. The plugin class is
:class:`panosuncg.render.plugins.PanoSensor`; this module needs no Mitsuba variant at import.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from panosuncg.errors import PanosuncgError

PLUGIN = "panosuncg_pano"
MODES = ("equirect", "cubemap")


def sensor_to_world(T_wc: np.ndarray) -> np.ndarray:
    """The sensor ``to_world`` matrix for a camera pose (SPEC section 1).

    Args:
        T_wc: [4, 4] camera-to-world rigid transform, OpenCV camera frame, metres.
    Returns:
        [4, 4] float64 matrix for :meth:`panosuncg.render.plugins.PanoSensor.set_pose`. The plugin's local frame
        is the OpenCV camera frame, so this is ``T_wc`` itself after validation.
    Raises:
        PanosuncgError: if ``T_wc`` is not a finite rigid transform.
    """
    T = np.asarray(T_wc, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise PanosuncgError(f"camera pose must be a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if (
        np.abs(R.T @ R - np.eye(3)).max() > 1e-5
        or abs(np.linalg.det(R) - 1.0) > 1e-5
        or np.abs(T[3] - [0, 0, 0, 1]).max() > 1e-9
    ):
        raise PanosuncgError("camera pose is not a rigid transform (rotation not orthonormal)")
    return T.copy()


def face_rotations() -> np.ndarray:
    """Cube face camera-to-panorama rotations E(theta_f), [6, 3, 3], paper order."""
    from panosuncg.geometry.cubemap import face_rotations_np

    return face_rotations_np()


def sensor_dict(mi: ModuleType, mode: str, height: int, spp: int) -> dict:
    """``mi.load_dict`` entry for a panoramic sensor with an RGB film and box filter
    (registers the plugin, :func:`panosuncg.render.plugins.register`).

    Args:
        mode: "equirect" (film 2H x H) or "cubemap" (film 6w x w, ``w = height // 2``).
        height: equirect height H in pixels.
        spp: samples per pixel of the sampler.
    """
    if mode not in MODES:
        raise PanosuncgError(f"camera mode must be one of {MODES}, got {mode!r}")
    from panosuncg.render import plugins

    plugins.register(mi)
    width, film_h = (2 * height, height) if mode == "equirect" else (6 * (height // 2), height // 2)
    return {
        "type": PLUGIN,
        "mode": mode,
        "film": {
            "type": "hdrfilm",
            "width": width,
            "height": film_h,
            "rfilter": {"type": "box"},
            "pixel_format": "rgb",
        },
        "sampler": {"type": "independent", "sample_count": int(spp)},
    }
