"""Analytic textured box rooms: a tiny 360-degree video dataset (the trainer's
``dataset = "synthetic"``, tests and demos).

A camera moves a few centimetres per frame inside an axis-aligned box (world z up);
depth is the exact range to the walls along each pixel ray and RGB is a smooth
procedural texture of the 3-D hit point, so a correctly warped pair matches exactly
up to interpolation (a convex room has no occlusions). Items have the format of
:class:`panosuncg.dataset.PanoSequenceDataset`; :func:`panosuncg.testing.write_room_dataset`
writes the same rooms in the SPEC section 5 layout (RGB, depth, poses) for prediction and scoring.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import Dataset

from panosuncg.geometry import (
    equirect_rays,
    face_rays,
    invert_pose,
    level_camera_rotation,
    make_pose,
    pose_vec_to_matrix,
)

SPLITS = ("train", "val", "test")


class Room:
    """One box room and camera trajectory, drawn from ``seed``.

    Attributes:
        lo, hi: [3] box corners, metres (world z up).
        T_wc: [frames, 4, 4] float64 camera-to-world poses.
    """

    def __init__(self, seed: int, frames: int):
        rng = np.random.default_rng(seed)
        half = rng.uniform([1.8, 1.8, 1.2], [3.5, 3.5, 1.6])
        self.lo, self.hi = -half, half
        self.lo[2], self.hi[2] = 0.0, 2 * half[2]
        self.freq = rng.normal(size=(3, 5, 3)) * 3.0  # [channel, term, xyz] rad/m
        self.phase = rng.uniform(0, 2 * np.pi, size=(3, 5))
        self.amp = rng.uniform(0.05, 0.15, size=(3, 5))
        self.tint = rng.uniform(0.3, 0.7, size=(3, 3))  # [wall axis, channel]
        start = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(1.2, 1.6)])
        heading = rng.uniform(0, 2 * np.pi)
        step = rng.uniform(0.08, 0.15)  # metres per frame (PanoSUNCG: ~0.1)
        yaw0, yaw_rate = rng.uniform(0, 2 * np.pi), rng.uniform(-0.1, 0.1)  # rad per frame
        k = np.arange(frames)
        pos = start + step * k[:, None] * np.array([np.cos(heading), np.sin(heading), 0.0])
        self.T_wc = make_pose(level_camera_rotation(yaw0 + yaw_rate * k), pos)

    def render(self, frame: int, rays: Tensor) -> tuple[Tensor, Tensor]:
        """RGB and range depth seen along camera-frame unit rays [..., 3] from ``frame``.

        Returns:
            ``(rgb [..., 3] in [0, 1], depth [...] metres)``, float32.
        """
        T = torch.as_tensor(self.T_wc[frame])
        d = rays.double() @ T[:3, :3].T
        o = T[:3, 3]
        lo, hi = torch.as_tensor(self.lo), torch.as_tensor(self.hi)
        safe = torch.where(d.abs() < 1e-12, torch.full_like(d, 1e-12), d)
        t_axis = torch.where(safe > 0, (hi - o) / safe, (lo - o) / safe)
        depth, axis = t_axis.min(-1)
        p = o + depth[..., None] * d
        waves = torch.sin(torch.einsum("ckx,...x->...ck", torch.as_tensor(self.freq), p) + torch.as_tensor(self.phase))
        rgb = torch.as_tensor(self.tint)[axis] + (torch.as_tensor(self.amp) * waves).sum(-1)
        return rgb.clamp(0, 1).float(), depth.float()


def _rays(mode: str, height: int) -> Tensor:
    return face_rays(height // 2) if mode == "cube" else equirect_rays(height)


def render_frame(room: Room, frame: int, mode: str, height: int) -> tuple[Tensor, Tensor]:
    """``(rgb, depth)`` of one frame: cube [6, 3, w, w], [6, 1, w, w] or equirect [3, H, W], [1, H, W]."""
    rgb, depth = room.render(frame, _rays(mode, height))
    return rgb.movedim(-1, -3), depth.unsqueeze(-3)


class SyntheticRoomDataset(Dataset):
    """Snippets from analytic box rooms, in the item format of PanoSequenceDataset.

    Args:
        n_scenes: rooms (one trajectory each). frames: frames per trajectory.
        snippet: odd snippet length S (target at S // 2). height: equirect height H
            (cube faces are H/2). mode: ``"equirect"`` or ``"cube"``. seed: base seed;
            ``split`` offsets it so splits never share a room.
    """

    def __init__(self, n_scenes: int = 4, frames: int = 8, snippet: int = 3, height: int = 32, mode: str = "cube", seed: int = 0, split: str = "train"):
        if snippet % 2 == 0 or snippet > frames:
            raise ValueError(f"snippet must be odd and at most frames ({frames}), got {snippet}")
        self.mode = "cube" if mode == "cube" else "equi"
        self.snippet, self.height = snippet, height
        base = seed * 1000 + 100 * SPLITS.index(split)
        self.rooms = [Room(base + i, frames) for i in range(n_scenes)]
        self.scenes = [f"synthetic_{base + i:05d}" for i in range(n_scenes)]
        half = snippet // 2
        self.index = [(r, t) for r in range(n_scenes) for t in range(half, frames - half)]
        self.noise = [_pose_noise(base + i) for i in range(n_scenes)]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int) -> dict:
        r, t = self.index[i]
        room, half = self.rooms[r], self.snippet // 2
        frames = list(range(t - half, t + half + 1))
        rgb, depth = zip(*(render_frame(room, f, self.mode, self.height) for f in frames), strict=True)
        T = torch.as_tensor(room.T_wc[frames])
        pose_gt = invert_pose(T) @ T[half]
        offset = torch.tensor(frames, dtype=torch.float64) - t
        pose_noisy = self.noise[r](offset) @ pose_gt
        d = depth[half]
        return {
            "rgb": torch.stack(rgb),
            "depth": d,
            "valid": d > 0,
            "pose_gt": pose_gt.float(),
            "pose_noisy": pose_noisy.float(),
            "scene": self.scenes[r],
            "traj": "traj_00",
            "frames": torch.tensor(frames, dtype=torch.int64),
        }


def _pose_noise(seed: int):
    """A constant-bias drift: rotation and translation errors growing with the frame offset."""
    rng = np.random.default_rng(seed + 7)
    rot_rate = torch.as_tensor(rng.choice([-1, 1], 3) * 0.004)  # rad per frame
    trans_rate = torch.as_tensor(rng.choice([-1, 1], 3) * 0.004)  # metres per frame

    def noise(offset: Tensor) -> Tensor:
        vec = torch.cat([trans_rate * offset[:, None], rot_rate * offset[:, None]], -1)
        return pose_vec_to_matrix(vec)

    return noise
