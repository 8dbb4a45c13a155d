"""panosuncg.scenes (see its modules)."""
