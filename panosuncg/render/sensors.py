"""Mitsuba sensor plugins written in Python (filled in by the rendering stage)."""

from types import ModuleType


def register_sensors(mi: ModuleType) -> None:
    """Register panosuncg's sensor plugins with Mitsuba (idempotent)."""
