"""The paper's "Noisy PoseGT" (SPEC section 7): phone-IMU constant biases, per frame interval.

Biases (the paper, citing Phone IMU 2016): gyroscope 8.1 mrad/s per axis,
accelerometer 15 mg0 on x and y and 25 mg0 on z (g0 = 9.80665 m/s^2), IMU axes =
camera axes (x right, y down, z forward). Each trajectory draws the six signs from
its seed, and all biases are multiplied by ``noise_scale``.

The noise enters where the method uses poses, the relative motion between frames. For
each consecutive pair i -> i+1 (dt = t_{i+1} - t_i) the biases are integrated over that
interval alone, starting from the true velocity at frame i (a visual-inertial tracker
re-anchors each interval). With the true relative motion ``T_i^-1 T_{i+1} = (R, t)`` in
frame i's camera frame, the noisy one is

    (Exp(b_g dt) R,  t + b_a dt^2 / 2),

about 0.16 deg and 6 mm at 5 fps and ``noise_scale`` 1. ``poses_noisy.txt`` chains
these noisy relative motions from the true first pose, so it drifts along the
trajectory as a tracker does, while each relative pose stays close to the truth.
(The first version integrated the biases over the whole trajectory: metres of drift,
relative poses dominated by noise.)

The true motion itself is not re-integrated from simulated accelerations, so gravity
leaking through the tilt error is not modelled: like the paper, the noisy poses are
the ground truth corrupted by the constant biases.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

G0 = 9.80665  # m/s^2
GYRO_BIAS = np.full(3, 8.1e-3)  # rad/s, per camera axis
ACCEL_BIAS = np.array([15e-3, 15e-3, 25e-3]) * G0  # m/s^2, camera x, y, z
GRAVITY = np.array([0.0, 0.0, -G0])  # world z-up


def noise_seed(seed: int, index: int) -> int:
    """The noise seed of trajectory ``index`` planned with ``seed`` (independent streams)."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def bias_vectors(seed: int, noise_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(gyro bias [3] rad/s, accel bias [3] m/s^2) in camera axes, signs drawn from ``seed``."""
    signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=6)
    return GYRO_BIAS * signs[:3] * noise_scale, ACCEL_BIAS * signs[3:] * noise_scale


def noise_model(seed: int, noise_scale: float) -> dict:
    """Description of the noise model for ``trajectory.json``."""
    bg, ba = bias_vectors(seed, noise_scale)
    return {
        "type": "imu_constant_bias",
        "reference": "ACCV 2018 Noisy PoseGT; biases of a phone IMU (gyro 8.1 mrad/s, accel 15/15/25 mg0)",
        "seed": int(seed),
        "noise_scale": float(noise_scale),
        "gyro_bias_rad_s": bg.tolist(),
        "accel_bias_m_s2": ba.tolist(),
        "axes": "camera (x right, y down, z forward)",
    }


def body_rates(T_wc: np.ndarray, timestamps: np.ndarray) -> np.ndarray:
    """Ground-truth mean body angular velocity over each frame interval -> [N-1, 3] rad/s."""
    R = Rotation.from_matrix(T_wc[:, :3, :3])
    dt = np.diff(timestamps)
    return (R[:-1].inv() * R[1:]).as_rotvec() / dt[:, None]


def noisy_relative_motions(T_wc: np.ndarray, timestamps: np.ndarray, seed: int, noise_scale: float = 1.0) -> np.ndarray:
    """Noisy consecutive motions ``T~_i^-1 T~_{i+1}`` [N-1, 4, 4] (SPEC section 7), vectorised."""
    T_wc = np.asarray(T_wc, dtype=np.float64)
    bg, ba = bias_vectors(seed, noise_scale)
    dt = np.diff(np.asarray(timestamps, dtype=np.float64))
    rel = np.linalg.inv(T_wc[:-1]) @ T_wc[1:]
    out = rel.copy()
    out[:, :3, :3] = Rotation.from_rotvec(bg[None] * dt[:, None]).as_matrix() @ rel[:, :3, :3]
    out[:, :3, 3] += 0.5 * ba[None] * dt[:, None] ** 2
    return out


def noisy_poses(T_wc: np.ndarray, timestamps: np.ndarray, seed: int, noise_scale: float = 1.0) -> np.ndarray:
    """Ground-truth poses [N, 4, 4] (timestamps [N] s) -> the chain of noisy relative motions [N, 4, 4].

    Starts at the true first pose; frame i+1 is frame i's noisy pose times the noisy
    motion of interval i (:func:`noisy_relative_motions`).
    """
    T_wc = np.asarray(T_wc, dtype=np.float64)
    out = T_wc.copy()
    for i, rel in enumerate(noisy_relative_motions(T_wc, timestamps, seed, noise_scale) if len(T_wc) > 1 else []):
        out[i + 1] = out[i] @ rel  # a running product: sequential by nature
    return out


def simulate_imu(T_wc: np.ndarray, timestamps: np.ndarray, seed: int, noise_scale: float = 1.0) -> np.ndarray:
    """Simulated IMU readings with the same biases, one row per frame -> [N, 7].

    Columns: timestamp (s), gyroscope x y z (rad/s), accelerometer x y z (m/s^2), in
    camera axes. Row i's gyroscope is the constant rate over [t_i, t_{i+1}] that turns
    frame i's noisy orientation into frame i+1's, ``log(Exp(b_g dt) R_i^T R_{i+1}) / dt``
    (the body rate plus the bias, up to second order; the last row repeats the previous
    rate), so integrating it reproduces :func:`noisy_poses`' orientations. The
    accelerometer is the specific force ``R_i^T (a_i - g)`` (a_i from second differences
    of the positions) plus the bias.
    """
    T_wc = np.asarray(T_wc, dtype=np.float64)
    _, ba = bias_vectors(seed, noise_scale)
    n = len(T_wc)
    gyro = np.zeros((n, 3))
    acc_w = np.zeros((n, 3))
    if n >= 2:
        rel = noisy_relative_motions(T_wc, timestamps, seed, noise_scale)
        w = Rotation.from_matrix(rel[:, :3, :3]).as_rotvec() / np.diff(timestamps)[:, None]
        gyro[:-1], gyro[-1] = w, w[-1]
    if n >= 3:
        p = T_wc[:, :3, 3]
        acc_w = np.gradient(np.gradient(p, timestamps, axis=0), timestamps, axis=0)
    f = np.einsum("nji,nj->ni", T_wc[:, :3, :3], acc_w - GRAVITY)
    return np.column_stack([timestamps, gyro, f + ba])
