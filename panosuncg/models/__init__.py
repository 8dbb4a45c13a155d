"""panosuncg.models (see its modules)."""
