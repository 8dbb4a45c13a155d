"""panosuncg.trajectories (see its modules)."""
