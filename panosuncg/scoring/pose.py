"""Pose metrics of SPEC section 6 (the paper's Table 2) and ATE, vectorised numpy.

Poses are camera-to-world ``T_wc`` [N, 4, 4]; ground truth Q, prediction P, frames
paired by index. For consecutive frames, with relative motions
``Q_rel = Q_i^-1 Q_{i+1}`` and ``P_rel = P_i^-1 P_{i+1}``:

    E_i = Q_rel^-1 P_rel,   RPE-T_i = |t(E_i)| (m),   RPE-R_i = angle(E_i) (deg, SO(3) log)

(``evo_rpe`` with ``--delta 1 --delta_unit f``, ``translation_part`` and
``angle_deg``). Relative-scale predictions are first scaled per trajectory by the
least-squares factor between the relative translations,
``s = sum_i <t(P_rel_i), t(Q_rel_i)> / sum_i |t(P_rel_i)|^2``, applied to the
predicted camera positions (which scales every ``t(P_rel_i)`` by s: the same as
``evo``'s ``PosePath3D.scale(s)``). ATE is the RMSE (also mean and median) of
position errors after a Sim(3) Umeyama alignment of predicted to ground-truth
positions (``evo_ape --align --correct_scale``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from panosuncg.geometry import relative_pose_np


def relative_motions(T_wc: np.ndarray) -> np.ndarray:
    """``T_i^-1 T_{i+1}`` for consecutive frames: [N, 4, 4] -> [N - 1, 4, 4]."""
    return relative_pose_np(T_wc[:-1], T_wc[1:])


def lsq_scale(P: np.ndarray, Q: np.ndarray) -> float:
    """Least-squares factor s minimising sum |s t(P_rel) - t(Q_rel)|^2 (1 if P never moves)."""
    tp = relative_motions(P)[:, :3, 3]
    tq = relative_motions(Q)[:, :3, 3]
    den = float(np.sum(tp * tp))
    return float(np.sum(tp * tq)) / den if den > 0 else 1.0


def scale_positions(P: np.ndarray, s: float) -> np.ndarray:
    """Copy of poses [N, 4, 4] with camera positions multiplied by ``s``."""
    out = P.copy()
    out[:, :3, 3] *= s
    return out


def rpe(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pair relative pose errors between consecutive frames.

    Args:
        P: predicted T_wc [N, 4, 4]. Q: ground-truth T_wc [N, 4, 4], N >= 2.
    Returns:
        ``(rpe_t [N-1] metres, rpe_r [N-1] degrees)``.
    """
    E = relative_pose_np(relative_motions(Q), relative_motions(P))
    rpe_t = np.linalg.norm(E[:, :3, 3], axis=-1)
    rpe_r = np.degrees(Rotation.from_matrix(E[:, :3, :3]).magnitude())
    return rpe_t, rpe_r


def umeyama_sim3(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Sim(3) (R, t, c) minimising sum |c R x_i + t - y_i|^2 (Umeyama 1991).

    Args:
        x, y: [N, 3] corresponding points (prediction, ground truth).
    Returns:
        R [3, 3], t [3], c (0 when x has no spread).
    """
    mx, my = x.mean(0), y.mean(0)
    xc, yc = x - mx, y - my
    var_x = float(np.mean(np.sum(xc * xc, axis=1)))
    U, D, Vt = np.linalg.svd(yc.T @ xc / len(x))
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1
    R = U @ S @ Vt
    c = float(np.trace(np.diag(D) @ S)) / var_x if var_x > 0 else 0.0
    return R, my - c * R @ mx, c


def ate_errors(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Position errors [N] (metres) after Sim(3) alignment of P's positions to Q's."""
    x, y = P[:, :3, 3], Q[:, :3, 3]
    R, t, c = umeyama_sim3(x, y)
    return np.linalg.norm(c * x @ R.T + t - y, axis=1)


def stats(x: np.ndarray) -> dict[str, float]:
    """mean, RMSE and median of errors [N]."""
    return {"mean": float(np.mean(x)), "rmse": float(np.sqrt(np.mean(x * x))), "median": float(np.median(x))}
