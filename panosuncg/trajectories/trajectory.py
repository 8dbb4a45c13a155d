"""The Trajectory record and its files (SPEC section 5):

``trajectory.json`` (fps, speed, planner parameters, seed, noise model),
``poses.txt`` (ground truth, TUM), ``poses_noisy.txt`` (SPEC section 7, TUM) and,
optionally, ``imu.csv`` (simulated gyroscope and accelerometer with the same biases).
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_json, write_json, write_text
from panosuncg.geometry.poses import read_tum, write_tum
from panosuncg.trajectories.noise import simulate_imu

SCHEMA_VERSION = 1
IMU_HEADER = "timestamp,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z"


@dataclass
class Trajectory:
    """A camera trajectory.

    Attributes:
        timestamps: float64 [N], seconds (frame_index / fps).
        T_wc: float64 [N, 4, 4], ground-truth camera-to-world poses (OpenCV camera,
            world z-up, metres).
        T_wc_noisy: float64 [N, 4, 4], the same corrupted by the IMU bias model.
        meta: JSON-serialisable description, written as ``trajectory.json``.
    """

    timestamps: np.ndarray
    T_wc: np.ndarray
    T_wc_noisy: np.ndarray
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.timestamps)

    @property
    def positions(self) -> np.ndarray:
        """Camera centres [N, 3] (m)."""
        return self.T_wc[:, :3, 3]


def save_trajectory(traj: Trajectory, out_dir: str | os.PathLike, imu: bool | None = None) -> Path:
    """Write a trajectory's files into ``out_dir`` (created), each atomically.

    ``imu`` (default: ``meta["config"]["imu"]``) also writes ``imu.csv``, one row per
    frame (see :func:`panosuncg.trajectories.noise.simulate_imu`). ``trajectory.json``
    is written last, so its presence means the directory is complete. Returns ``out_dir``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_tum(out / "poses.txt", traj.timestamps, traj.T_wc)
    write_tum(out / "poses_noisy.txt", traj.timestamps, traj.T_wc_noisy)
    if imu is None:
        imu = bool(traj.meta.get("config", {}).get("imu", False))
    if imu:
        noise = traj.meta["noise_model"]
        rows = simulate_imu(traj.T_wc, traj.timestamps, noise["seed"], noise["noise_scale"])
        buf = io.StringIO()
        np.savetxt(buf, rows, delimiter=",", fmt="%.9g", header=IMU_HEADER, comments="")
        write_text(out / "imu.csv", buf.getvalue())
    write_json(out / "trajectory.json", {**traj.meta, "files": _file_list(imu)})
    return out


def _file_list(imu: bool) -> list[str]:
    return ["poses.txt", "poses_noisy.txt"] + (["imu.csv"] if imu else [])


def load_trajectory(traj_dir: str | os.PathLike) -> Trajectory:
    """Read a directory written by :func:`save_trajectory`."""
    d = Path(traj_dir)
    if not (d / "trajectory.json").is_file():
        raise PanosuncgError("not a trajectory directory (no trajectory.json)", d)
    meta = read_json(d / "trajectory.json")
    t, T = read_tum(d / "poses.txt")
    t_noisy, T_noisy = read_tum(d / "poses_noisy.txt")
    if len(t_noisy) != len(t) or not np.allclose(t_noisy, t, atol=1e-6):
        raise PanosuncgError("poses_noisy.txt does not have the frames of poses.txt", d)
    meta.pop("files", None)
    return Trajectory(timestamps=t, T_wc=T, T_wc_noisy=T_noisy, meta=meta)
