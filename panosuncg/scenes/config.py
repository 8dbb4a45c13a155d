"""Scene generator parameters: a pydantic model and the TOML presets shipped in the package.

A preset is a readable TOML file (``panosuncg/presets/scenes/<name>.toml``) with
the sections of :class:`SceneConfig`; a file may start from one with ``extends = "tiny"``.
Files are read by :mod:`panosuncg.config`: unknown keys, wrong types and impossible values
are rejected with one :class:`PanosuncgError`, ``<file>: <dotted.key>: <problem>``.
"""

from __future__ import annotations

import os
from typing import Annotated, Literal

from pydantic import Field, model_validator

from panosuncg.config import ConfigModel, load, validate
from panosuncg.presets import SCENES as PRESETS

ROOM_TYPES = ("living_room", "bedroom", "kitchen", "bathroom", "office", "corridor")
RoomType = Literal["living_room", "bedroom", "kitchen", "bathroom", "office", "corridor"]

PosFloat = Annotated[float, Field(gt=0)]
UnitFloat = Annotated[float, Field(ge=0, le=1)]


def _check_range(name: str, r: tuple[float, float]) -> None:
    if r[0] > r[1]:
        raise ValueError(f"{name}: lower bound {r[0]} exceeds upper bound {r[1]}")


class LayoutConfig(ConfigModel):
    """Floor plan. Ranges are ``[min, max]``, drawn uniformly per scene (rooms: per scene)."""

    rooms: tuple[Annotated[int, Field(ge=1, le=10)], Annotated[int, Field(ge=1, le=10)]] = (4, 10)
    room_types: list[RoomType] | None = Field(
        default=None, min_length=1, max_length=12,
        description="explicit room types (overrides `rooms`); first is the hub",
    )
    area_scale: tuple[PosFloat, PosFloat] = (0.9, 1.2)
    floor_area: tuple[PosFloat, PosFloat] = Field(
        default=(60.0, 200.0), description="total free floor [min, max] m^2 of homes (4+ rooms with a living room)",
    )
    corridor_width: tuple[Annotated[float, Field(ge=1.2, le=2.5)], Annotated[float, Field(ge=1.2, le=2.5)]] = (1.3, 1.7)
    open_plan_probability: UnitFloat = 0.6
    ceiling_height: tuple[Annotated[float, Field(ge=2.3, le=4.0)], Annotated[float, Field(ge=2.3, le=4.0)]] = (2.4, 3.2)
    wall_thickness: tuple[Annotated[float, Field(ge=0.05, le=0.4)], Annotated[float, Field(ge=0.05, le=0.4)]] = (0.1, 0.2)
    door_width: tuple[Annotated[float, Field(ge=0.9, le=1.6)], Annotated[float, Field(ge=0.9, le=1.6)]] = (0.9, 1.05)
    door_height: tuple[Annotated[float, Field(ge=2.0, le=2.3)], Annotated[float, Field(ge=2.0, le=2.3)]] = (2.05, 2.2)
    l_shape_probability: UnitFloat = 0.5
    extra_door_probability: UnitFloat = 0.25
    windows_per_room: tuple[Annotated[int, Field(ge=0, le=4)], Annotated[int, Field(ge=0, le=4)]] = (1, 2)
    entrance_door: bool = True

    @model_validator(mode="after")
    def _ranges(self) -> LayoutConfig:
        for name in ("rooms", "area_scale", "ceiling_height", "wall_thickness", "door_width",
                     "door_height", "windows_per_room", "corridor_width", "floor_area"):
            _check_range(name, getattr(self, name))
        return self


class FurnitureConfig(ConfigModel):
    """Furnishing. ``density`` scales the probability of every optional item (1 = default)."""

    density: Annotated[float, Field(ge=0, le=3)] = 1.0
    clutter: Annotated[float, Field(ge=0, le=3)] = 1.0
    max_objects_per_room: Annotated[int, Field(ge=0, le=200)] = 40


class MaterialsConfig(ConfigModel):
    """Procedural textures: square, ``texture_px`` pixels a side (power of two)."""

    texture_px: Literal[64, 128, 256, 512, 1024] = 256
    glossy_probability: UnitFloat = 0.6


class LightingConfig(ConfigModel):
    """Emitters. Radiance is linear RGB (W/(m^2 sr)-like units of Mitsuba's `area` emitter).

    With ``daylight`` each scene draws a sun position and weather (from its seed, see
    :mod:`panosuncg.scenes.daylight`); the window panels show and emit that sky and the
    sun shines in through the windows. Without it they show a flat picture of radiance
    ``window_radiance``. ``exposure`` multiplies every emitter (the camera's exposure,
    fixed per preset so that consecutive frames keep their brightness).
    """

    ceiling_radiance: PosFloat = 24.0
    light_area_fraction: Annotated[float, Field(gt=0, le=0.2)] = 0.05
    window_radiance: PosFloat = 0.9
    daylight: bool = True
    sun_elevation: tuple[Annotated[float, Field(ge=1, le=90)], Annotated[float, Field(ge=1, le=90)]] = (8.0, 65.0)
    overcast_probability: UnitFloat = 0.3
    sky_radiance: PosFloat = 1.0
    sun_irradiance: Annotated[float, Field(ge=0)] = 10.0
    lamps_in_daylight: Annotated[float, Field(ge=0, le=1)] = 0.5
    exposure: PosFloat = 1.25

    @model_validator(mode="after")
    def _ranges(self) -> LightingConfig:
        _check_range("sun_elevation", self.sun_elevation)
        return self


class SceneConfig(ConfigModel):
    """All parameters of :func:`panosuncg.scenes.generate_scene`."""

    name: str = "custom"
    layout: LayoutConfig = LayoutConfig()
    furniture: FurnitureConfig = FurnitureConfig()
    materials: MaterialsConfig = MaterialsConfig()
    lighting: LightingConfig = LightingConfig()


def config_from_dict(data: dict, source: str | os.PathLike | None = None, prefix: str = "") -> SceneConfig:
    """Validate a parsed config mapping; raises PanosuncgError naming ``source`` and the key."""
    return validate(SceneConfig, data, source, prefix)


def load_config(path: str | os.PathLike) -> SceneConfig:
    """Read and validate a scene config file (or a preset name); ``name`` defaults to the file's stem."""
    return load(SceneConfig, path, PRESETS)


def preset_names() -> list[str]:
    """Names of the scene presets shipped in the package (``panosuncg/presets/scenes/``)."""
    return PRESETS.names()


def load_preset(name: str) -> SceneConfig:
    """Load the packaged preset ``<name>.toml``; raises PanosuncgError listing the presets."""
    PRESETS.file(name)  # a preset, never a file of that name
    return load(SceneConfig, name, PRESETS)
