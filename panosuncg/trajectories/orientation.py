"""Camera orientation models and pose assembly (SPEC section 1 conventions).

A camera with yaw ``psi`` looks along world ``(cos psi, sin psi, 0)``; pitch turns the
optical axis up (rotation about the camera's +x, right), roll turns about the optical
axis (camera +z). At zero yaw, pitch and roll, ``R_wc`` has columns (-y_w, -z_w, +x_w).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial.transform import Rotation

from panosuncg.geometry.poses import level_camera_rotation, make_pose
from panosuncg.trajectories.config import TrajectoryConfig


def poses_from_angles(
    positions: np.ndarray, yaw: np.ndarray, pitch: np.ndarray | None = None, roll: np.ndarray | None = None
) -> np.ndarray:
    """Camera-to-world poses from positions [N, 3] (m) and yaw/pitch/roll [N] (rad) -> [N, 4, 4]."""
    n = len(positions)
    pitch = np.zeros(n) if pitch is None else pitch
    roll = np.zeros(n) if roll is None else roll
    R_cam = Rotation.from_euler("XZ", np.column_stack([pitch, roll])).as_matrix()
    return make_pose(level_camera_rotation(yaw) @ R_cam, positions)


def rate_limit(angle: np.ndarray, max_step: float) -> np.ndarray:
    """Track an unwrapped angle [N] with steps bounded by ``max_step`` (rad per frame).

    A forward and a backward rate-limited pass are averaged: each obeys the bound, so
    their mean does too, and the lag of one pass cancels the lead of the other.
    """
    def one_pass(a: np.ndarray) -> np.ndarray:
        out = np.empty_like(a)
        out[0] = a[0]
        for i in range(1, len(a)):
            out[i] = out[i - 1] + np.clip(a[i] - out[i - 1], -max_step, max_step)
        return out

    return 0.5 * (one_pass(angle) + one_pass(angle[::-1])[::-1])


def path_heading(xy: np.ndarray) -> np.ndarray:
    """Unwrapped direction of travel [N] (rad) of a sampled planar path [N, 2]."""
    d = np.gradient(xy, axis=0)
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


def heading_yaw(xy: np.ndarray, fps: float, max_yaw_rate: float, smoothing: float) -> np.ndarray:
    """Heading-following yaw [N] (rad): smoothed travel direction, turn rate <= max_yaw_rate (rad/s)."""
    yaw = path_heading(xy)
    if smoothing > 0 and len(yaw) > 1:
        yaw = gaussian_filter1d(yaw, smoothing * fps, mode="nearest")
    return rate_limit(yaw, max_yaw_rate / fps)


def smooth_noise(n: int, fps: float, corr_time: float, rng: np.random.Generator, dims: int) -> np.ndarray:
    """Smooth unit-variance noise [n, dims]: white noise low-passed with sigma = corr_time.

    Normalised analytically (a Gaussian kernel of sigma s samples scales the variance
    of white noise by 1 / (2 sqrt(pi) s)), clipped to 3 sigma.
    """
    s = max(corr_time * fps, 0.5)
    pad = int(np.ceil(4 * s))
    w = rng.standard_normal((n + 2 * pad, dims))
    f = gaussian_filter1d(w, s, axis=0, mode="wrap")[pad:pad + n]
    return np.clip(f * np.sqrt(2 * np.sqrt(np.pi) * s), -3.0, 3.0)


def camera_poses(config: TrajectoryConfig, points: np.ndarray, jitter: np.ndarray) -> np.ndarray:
    """Poses [N, 4, 4] along constant-speed points [N, 3] with the configured orientation model.

    ``jitter`` [N, 3] is unit smooth noise (:func:`smooth_noise`) used by "handheld" as
    pitch, roll and height offsets of std ``jitter_angle``, ``jitter_angle`` and
    ``jitter_height``; "fixed" keeps the initial heading.
    """
    yaw = heading_yaw(points[:, :2], config.fps, config.max_yaw_rate, config.heading_smoothing)
    if config.orientation == "fixed":
        return poses_from_angles(points, np.full(len(points), yaw[0]))
    if config.orientation == "heading":
        return poses_from_angles(points, yaw)
    p = points.copy()
    p[:, 2] += config.jitter_height * jitter[:, 2]
    return poses_from_angles(p, yaw, config.jitter_angle * jitter[:, 0], config.jitter_angle * jitter[:, 1])
