"""panosuncg.bench (see its modules)."""
