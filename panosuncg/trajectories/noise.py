"""The paper's "Noisy PoseGT" (SPEC section 7): phone-IMU constant biases along the motion.

Biases (the paper, citing Phone IMU 2016): gyroscope 8.1 mrad/s per axis,
accelerometer 15 mg0 on x and y and 25 mg0 on z (g0 = 9.80665 m/s^2), IMU axes =
camera axes (x right, y down, z forward). Each trajectory draws the six signs from
its seed, and all biases are multiplied by ``noise_scale``.

Integration, frame interval i = [t_i, t_{i+1}]:

* gyroscope: the ground-truth body rate ``w_i = log(R_i^T R_{i+1}) / dt`` plus the bias
  ``b_g``; the noisy orientation integrates it, ``R~_{i+1} = R~_i Exp((w_i + b_g) dt)``,
  from ``R~_0 = R_0``. Without rotation the drift is exactly ``Exp(b_g t)``: an angle
  ``|b_g| t``.
* accelerometer: the bias ``b_a``, rotated into the world by the current noisy
  orientation, is integrated twice into a position error, ``e_{i+1} = e_i + v_i dt +
  (R~_i b_a) dt^2 / 2``, ``v_{i+1} = v_i + R~_i b_a dt``, added to the ground-truth
  position. For a camera that does not turn, ``|e| = |b_a| t^2 / 2``.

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


def noisy_poses(T_wc: np.ndarray, timestamps: np.ndarray, seed: int, noise_scale: float = 1.0) -> np.ndarray:
    """Corrupt ground-truth poses [N, 4, 4] (timestamps [N] s) with the IMU bias model -> [N, 4, 4]."""
    T_wc = np.asarray(T_wc, dtype=np.float64)
    n = len(T_wc)
    out = T_wc.copy()
    if n < 2:
        return out
    bg, ba = bias_vectors(seed, noise_scale)
    dt = np.diff(timestamps)
    steps = Rotation.from_rotvec((body_rates(T_wc, timestamps) + bg) * dt[:, None])
    R = Rotation.from_matrix(T_wc[0, :3, :3])
    err = np.zeros(3)
    vel = np.zeros(3)
    for i in range(n - 1):
        acc = R.apply(ba)
        err = err + vel * dt[i] + 0.5 * acc * dt[i] ** 2
        vel = vel + acc * dt[i]
        R = R * steps[i]
        out[i + 1, :3, :3] = R.as_matrix()
        out[i + 1, :3, 3] = T_wc[i + 1, :3, 3] + err
    return out


def simulate_imu(T_wc: np.ndarray, timestamps: np.ndarray, seed: int, noise_scale: float = 1.0) -> np.ndarray:
    """Simulated IMU readings with the same biases, one row per frame -> [N, 7].

    Columns: timestamp (s), gyroscope x y z (rad/s), accelerometer x y z (m/s^2), in
    camera axes. Row i's gyroscope is the mean body rate over [t_i, t_{i+1}] plus the
    bias (the last row repeats the previous rate), so integrating it as
    :func:`noisy_poses` does reproduces the noisy orientations. The accelerometer is the
    specific force ``R_i^T (a_i - g)`` (a_i from second differences of the positions)
    plus the bias.
    """
    T_wc = np.asarray(T_wc, dtype=np.float64)
    bg, ba = bias_vectors(seed, noise_scale)
    n = len(T_wc)
    gyro = np.zeros((n, 3))
    acc_w = np.zeros((n, 3))
    if n >= 2:
        w = body_rates(T_wc, timestamps)
        gyro[:-1], gyro[-1] = w, w[-1]
    if n >= 3:
        p = T_wc[:, :3, 3]
        acc_w = np.gradient(np.gradient(p, timestamps, axis=0), timestamps, axis=0)
    f = np.einsum("nji,nj->ni", T_wc[:, :3, :3], acc_w - GRAVITY)
    return np.column_stack([timestamps, gyro + bg, f + ba])
