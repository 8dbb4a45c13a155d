"""panosuncg.data (see its modules)."""
