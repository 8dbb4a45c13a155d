"""Pose scores of a submission for issue 22's Table 2: RPE at consecutive frames and at the
training stride, each beside the zero-motion floor (a prediction that never moves).

The RPE follows the harness (``panosuncg.scoring.pose``, SPEC section 6): per trajectory the
predicted positions are scaled by the least-squares factor of the consecutive relative
translations, then for pairs (i, i + delta) ``E = Q_rel^-1 P_rel``, RPE-T = |t(E)| (m),
RPE-R = angle(E) (deg); means are pooled over all pairs of the split.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from panosuncg.fileio import read_json
from panosuncg.geometry import read_tum, relative_pose_np
from panosuncg.scoring import pose


def rpe_delta(P: np.ndarray, Q: np.ndarray, delta: int) -> tuple[np.ndarray, np.ndarray]:
    """Errors of the motions between frames ``delta`` apart: T_wc [N, 4, 4] each -> ([N-delta] m, [N-delta] deg)."""
    rel_p = relative_pose_np(P[:-delta], P[delta:])
    rel_q = relative_pose_np(Q[:-delta], Q[delta:])
    E = relative_pose_np(rel_q, rel_p)
    return np.linalg.norm(E[:, :3, 3], axis=-1), np.degrees(Rotation.from_matrix(E[:, :3, :3]).magnitude())


def pose_scores(submission: str | os.PathLike, dataset: str | os.PathLike, split: str, stride: int) -> dict:
    """``{"consecutive": {...}, "stride": {...}, "zero_motion": {"consecutive", "stride"}}``,
    each ``{"delta", "pairs", "rpe_t", "rpe_r"}`` (means, metres / degrees)."""
    submission, dataset = Path(submission), Path(dataset)
    manifest = read_json(dataset / "dataset.json")
    scenes = set(manifest["splits"][split])
    keys = sorted(k for k in manifest["trajectories"] if k.split("/")[0] in scenes)
    acc: dict[tuple[str, int], list[list[np.ndarray]]] = {}
    for key in keys:
        _, Q = read_tum(dataset / key / "poses.txt")
        _, P = read_tum(submission / key / "poses.txt")
        Ps = pose.scale_positions(P, pose.lsq_scale(P, Q))
        zero = np.broadcast_to(np.eye(4), Q.shape).copy()
        for name, pred in (("pred", Ps), ("zero", zero)):
            for delta in sorted({1, stride}):
                if len(Q) > delta:
                    rt, rr = rpe_delta(pred, Q, delta)
                    slot = acc.setdefault((name, delta), [[], []])
                    slot[0].append(rt)
                    slot[1].append(rr)

    def summary(name: str, delta: int) -> dict:
        rt, rr = (np.concatenate(x) for x in acc[(name, delta)])
        return {"delta": delta, "pairs": int(rt.size), "rpe_t": float(rt.mean()), "rpe_r": float(rr.mean())}

    return {
        "consecutive": summary("pred", 1),
        "stride": summary("pred", stride),
        "zero_motion": {"consecutive": summary("zero", 1), "stride": summary("zero", stride)},
    }
