"""Planner settings: one validated, serialisable object (stored in ``trajectory.json``)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from panosuncg.config import ConfigModel

Orientation = Literal["heading", "fixed", "handheld"]


class TrajectoryConfig(ConfigModel):
    """Everything that shapes a camera trajectory. Units: metres, seconds, radians.

    The defaults reproduce PanoSUNCG's capture: ~45 frames per trajectory at 5 fps
    (the rate the paper extracted its videos at) and a walking speed of 0.5 m/s,
    i.e. 0.1 m between frames.
    """

    fps: float = Field(5.0, gt=0, description="frame rate (1/s)")
    speed: float = Field(0.5, gt=0, description="constant walking speed (m/s)")
    frames: int = Field(45, ge=2, description="target trajectory length in frames")
    min_frames: int = Field(
        10, ge=2, description="shortest trajectory accepted (with a warning) when `frames` does not fit"
    )
    clearance: float = Field(0.35, ge=0, description="minimum camera-to-geometry distance (m)")
    height_range: tuple[float, float] = Field(
        (1.35, 1.6), description="camera height above the floor, drawn per trajectory (m)"
    )
    orientation: Orientation = Field("heading", description="heading | fixed | handheld")
    min_turn_radius: float = Field(
        0.1, ge=0, description="sharpest bend of the path (m); planned paths with a tighter one are re-planned"
    )
    max_yaw_rate: float = Field(
        math.radians(45.0), gt=0, description="bound on the heading's turn rate (rad/s)"
    )
    jitter_angle: float = Field(
        math.radians(1.5), ge=0, description="handheld: std of pitch and roll jitter (rad)"
    )
    jitter_height: float = Field(0.015, ge=0, description="handheld: std of height jitter (m)")
    jitter_time: float = Field(0.8, gt=0, description="handheld: jitter correlation time (s)")
    noise_scale: float = Field(1.0, ge=0, description="multiplier of the IMU biases (SPEC section 7)")
    imu: bool = Field(False, description="also write imu.csv (simulated gyro and accelerometer)")
    cell_size: float = Field(0.05, gt=0, le=0.25, description="free-space grid cell (m)")
    grid_margin: float = Field(
        0.05, ge=0, description="extra clearance on the grid, absorbing rasterisation error (m)"
    )
    obstacle_low: float = Field(
        0.1, ge=0, description="geometry above this height blocks walking (m); below it is floor"
    )
    floor_tolerance: float = Field(0.05, ge=0, description="floor hits accepted within z in [-tol, obstacle_low]")
    centre_weight: float = Field(
        3.0, ge=0, description="extra path cost near obstacles, pulling paths to the middle"
    )
    centre_distance: float = Field(1.0, gt=0, description="distance beyond which the middle pull stops (m)")
    smoothing: float = Field(0.4, ge=0, description="Gaussian smoothing of the path, sigma (m)")
    heading_smoothing: float = Field(0.4, ge=0, description="Gaussian smoothing of the heading, sigma (s)")
    door_fraction: float = Field(
        0.4, ge=0, le=1, description="share of trajectories planned through a door (multi-room scenes)"
    )
    region_merge: float = Field(
        0.6, gt=0, le=1,
        description="free-space regions merge into one room when their saddle is at least this share of the smaller peak",
    )
    max_legs: int = Field(6, ge=1, description="most goal-to-goal legs chained to reach the length")

    @model_validator(mode="after")
    def _short_targets(self) -> TrajectoryConfig:
        """An unset ``min_frames`` never exceeds ``frames`` (``--frames 6`` just works).

        (An after-validator: a before-validator would hand nested data on as Python objects,
        which strict validation of a file's arrays as tuples refuses.)"""
        if "min_frames" not in self.model_fields_set and "frames" in self.model_fields_set:
            object.__setattr__(self, "min_frames", min(10, max(2, self.frames)))
        return self

    @model_validator(mode="after")
    def _check(self) -> TrajectoryConfig:
        lo, hi = self.height_range
        if not 0 < lo <= hi:
            raise ValueError(f"height_range must satisfy 0 < low <= high, got {self.height_range}")
        # Everything below obstacle_low counts as floor: the camera must clear it vertically.
        if lo - self.clearance - 3 * self.jitter_height < self.obstacle_low:
            raise ValueError(
                "height_range low minus clearance (and 3 sigma of height jitter) must stay above "
                f"obstacle_low={self.obstacle_low} m"
            )
        if self.min_frames > self.frames:
            raise ValueError("min_frames must not exceed frames")
        return self


    @property
    def step(self) -> float:
        """Distance between consecutive frames (m)."""
        return self.speed / self.fps

    @property
    def max_turn(self) -> float:
        """Largest change of travel direction between consecutive frame steps (rad)."""
        return math.pi if self.min_turn_radius <= self.step / 2 else 2 * math.asin(self.step / (2 * self.min_turn_radius))

    @property
    def obstacle_high(self) -> float:
        """Top of the obstacle slab (m): the highest camera plus its clearance and jitter."""
        jitter = 3 * self.jitter_height if self.orientation == "handheld" else 0.0
        return self.height_range[1] + jitter + self.clearance
