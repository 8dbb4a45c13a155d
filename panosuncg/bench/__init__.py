"""Benchmark harness: strict validation and exact scoring of submissions (SPEC section 6).

``score(submission, gt_root, split="test") -> Report``; ``leaderboard(paths, metric)``.
Metric definitions are in :mod:`panosuncg.bench.metrics` (depth) and
:mod:`panosuncg.bench.pose` (RPE, ATE); ground-truth access in :mod:`panosuncg.bench.gt`.
"""

from panosuncg.bench.leaderboard import leaderboard, leaderboard_markdown, rank
from panosuncg.bench.metrics import NAMES as DEPTH_METRICS
from panosuncg.bench.metrics import image_metrics
from panosuncg.bench.pose import ate_errors, lsq_scale, rpe, umeyama_sim3
from panosuncg.bench.problems import Problem, Problems
from panosuncg.bench.report import POSE_NAMES as POSE_METRICS
from panosuncg.bench.report import Report
from panosuncg.bench.scoring import score

__all__ = [
    "DEPTH_METRICS",
    "POSE_METRICS",
    "Problem",
    "Problems",
    "Report",
    "ate_errors",
    "image_metrics",
    "leaderboard",
    "leaderboard_markdown",
    "lsq_scale",
    "rank",
    "rpe",
    "score",
    "umeyama_sim3",
]
