"""panosuncg.render (see its modules)."""
