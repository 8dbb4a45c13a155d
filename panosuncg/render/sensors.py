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

The pose lives in an opaque Dr.Jit variable (:meth:`PanoSensor.set_pose`), so moving
the camera between frames reuses the compiled kernels instead of recompiling.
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
        [4, 4] float64 matrix for :meth:`PanoSensor.set_pose`. The plugin's local frame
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


def _make_class(mi: ModuleType) -> type:
    import drjit as dr

    class PanoSensor(mi.Sensor):
        """Panoramic camera: ``mode`` "equirect" (film 2H x H) or "cubemap" (film 6w x w)."""

        def __init__(self, props):
            super().__init__(props)
            self.mode = props.get("mode", "equirect")
            if self.mode not in MODES:
                raise PanosuncgError(f"sensor mode must be one of {MODES}, got {self.mode!r}")
            if self.mode == "cubemap":
                rot = face_rotations()  # [6, 3, 3] row-major
                self.face_rot = mi.Float(rot.reshape(-1).astype(np.float32))
            self.set_pose(np.array(props.get("to_world", mi.ScalarTransform4f()).matrix, dtype=np.float64))

        def set_pose(self, T_wc: np.ndarray) -> None:
            """Move the camera to ``T_wc`` [4, 4] (camera-to-world) without recompiling."""
            M = sensor_to_world(T_wc).astype(np.float32)
            self.origin = mi.Point3f(*[float(x) for x in M[:3, 3]])
            self.rot = mi.Matrix3f(M[:3, :3])
            dr.make_opaque(self.origin, self.rot)

        def local_directions(self, p):
            """Unit camera-frame directions for film positions ``p`` (mi.Point2f in [0,1)^2)."""
            if self.mode == "equirect":
                lon = 2.0 * dr.pi * p.x - dr.pi
                lat = dr.pi * p.y - 0.5 * dr.pi
                c = dr.cos(lat)
                return mi.Vector3f(c * dr.sin(lon), dr.sin(lat), c * dr.cos(lon))
            fx = p.x * 6.0
            face = mi.UInt32(dr.clip(dr.floor(fx), 0.0, 5.0))
            a = 2.0 * (fx - mi.Float(face)) - 1.0  # face-right, [-1, 1)
            b = 2.0 * p.y - 1.0  # face-down
            base = face * 9
            col = [dr.gather(mi.Float, self.face_rot, base + k) for k in range(9)]
            d = mi.Vector3f(
                col[0] * a + col[1] * b + col[2],
                col[3] * a + col[4] * b + col[5],
                col[6] * a + col[7] * b + col[8],
            )
            return dr.normalize(d)

        def world_rays(self, p, time=0.0, wavelengths=None):
            d_local = self.local_directions(p)
            d = dr.normalize(self.rot @ d_local)
            if wavelengths is None:
                return mi.Ray3f(self.origin, d)
            return mi.Ray3f(self.origin, d, time, wavelengths)

        def sample_ray(self, time, wavelength_sample, position_sample, aperture_sample, active=True):
            wavelengths, weight = self.sample_wavelengths(
                dr.zeros(mi.SurfaceInteraction3f), wavelength_sample, active
            )
            return self.world_rays(position_sample, time, wavelengths), weight

        def sample_ray_differential(self, time, wavelength_sample, position_sample, aperture_sample, active=True):
            ray, weight = self.sample_ray(time, wavelength_sample, position_sample, aperture_sample, active)
            return mi.RayDifferential3f(ray), weight

        def bbox(self):
            return mi.ScalarBoundingBox3f()

        def traverse(self, callback):
            super().traverse(callback)

        def to_string(self):
            return f"PanoSensor[mode={self.mode}]"

    return PanoSensor


_registered: dict[str, type] = {}


def register_sensors(mi: ModuleType) -> None:
    """Register panosuncg's sensor plugins with Mitsuba (idempotent per variant)."""
    variant = mi.variant()
    if variant in _registered:
        return
    cls = _make_class(mi)
    mi.register_sensor(PLUGIN, lambda props: cls(props))
    _registered[variant] = cls


def sensor_dict(mi: ModuleType, mode: str, height: int, spp: int) -> dict:
    """``mi.load_dict`` entry for a panoramic sensor with an RGB film and box filter.

    Args:
        mode: "equirect" (film 2H x H) or "cubemap" (film 6w x w, ``w = height // 2``).
        height: equirect height H in pixels.
        spp: samples per pixel of the sampler.
    """
    if mode not in MODES:
        raise PanosuncgError(f"camera mode must be one of {MODES}, got {mode!r}")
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
