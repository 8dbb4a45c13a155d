"""Camera trajectories: automatic (collision-free, smooth, reproducible) or hand-authored,
with ground-truth and IMU-bias noisy poses (SPEC sections 1, 5 and 7).

Typical use::

    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories, save_trajectory
    for i, traj in enumerate(plan_trajectories(scene, count=5, seed=0)):
        save_trajectory(traj, out / f"traj_{i:02d}")
"""

from panosuncg.scenes.freespace import FreeSpace, compute_free_space
from panosuncg.trajectories.config import TrajectoryConfig
from panosuncg.trajectories.noise import noisy_poses, simulate_imu
from panosuncg.trajectories.planner import Planner, plan_trajectories
from panosuncg.trajectories.plot import plot_trajectories
from panosuncg.trajectories.trajectory import Trajectory, load_trajectory, save_trajectory
from panosuncg.trajectories.validate import Violation, validate_trajectory
from panosuncg.trajectories.waypoints import from_waypoints, read_waypoints

__all__ = [
    "FreeSpace",
    "Planner",
    "Trajectory",
    "TrajectoryConfig",
    "Violation",
    "compute_free_space",
    "from_waypoints",
    "load_trajectory",
    "noisy_poses",
    "plan_trajectories",
    "plot_trajectories",
    "read_waypoints",
    "save_trajectory",
    "simulate_imu",
    "validate_trajectory",
]
