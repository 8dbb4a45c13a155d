"""The scoring stage: strict validation and exact scoring of submissions (SPEC section 6).

Needs only the base install (``panosuncg[scoring]``): no Mitsuba, torch or Dask (scoring
cube-layout depth loads torch).

``score(submission, gt_root, split="test") -> Report``; ``leaderboard(paths, metric)``.
Metric definitions are in :mod:`panosuncg.scoring.metrics` (depth) and
:mod:`panosuncg.scoring.pose` (RPE, ATE); ground-truth access in :mod:`panosuncg.scoring.gt`.
"""

from panosuncg.scoring.leaderboard import leaderboard, leaderboard_markdown, rank
from panosuncg.scoring.metrics import NAMES as DEPTH_METRICS
from panosuncg.scoring.metrics import image_metrics
from panosuncg.scoring.pose import ate_errors, lsq_scale, rpe, umeyama_sim3
from panosuncg.scoring.problems import Problem, Problems
from panosuncg.scoring.report import POSE_NAMES as POSE_METRICS
from panosuncg.scoring.report import Report
from panosuncg.scoring.scoring import score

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
