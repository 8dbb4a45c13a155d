"""Top-down PNG of trajectories over the floor plan rasterised from the mesh."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import trimesh

from panosuncg.fileio import atomic_path
from panosuncg.scenes.freespace import FreeSpace
from panosuncg.trajectories.config import TrajectoryConfig
from panosuncg.trajectories.trajectory import Trajectory


def plot_trajectories(
    mesh: trimesh.Trimesh,
    trajectories: Sequence[Trajectory],
    path: str | os.PathLike,
    config: TrajectoryConfig | None = None,
    free_space: FreeSpace | None = None,
    labels: Sequence[str] | None = None,
) -> None:
    """Write a top-down plot: floor (light), obstacles at camera height (dark), the
    region closer than the clearance (tinted), and each trajectory with its start,
    end and a viewing-direction tick every second.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from panosuncg.trajectories.planner import free_space_for

    config = config or TrajectoryConfig()
    fs = free_space or free_space_for(mesh, config)
    img = np.ones(fs.shape + (3,))
    img[~fs.walkable] = (0.85, 0.85, 0.85)
    img[fs.walkable & (fs.dist < config.clearance)] = (0.97, 0.86, 0.80)
    img[fs.obstacle] = (0.25, 0.25, 0.28)

    h, w = fs.shape
    fig, ax = plt.subplots(figsize=(min(12, 3 + 7 * w / max(h, w)), min(12, 3 + 7 * h / max(h, w))), dpi=110)
    ax.imshow(img, origin="lower", extent=fs.extent(), interpolation="nearest")
    colors = plt.get_cmap("tab10")
    for i, tr in enumerate(trajectories):
        c = colors(i % 10)
        p = tr.positions
        name = labels[i] if labels is not None else f"traj_{i:02d}"
        ax.plot(p[:, 0], p[:, 1], "-", color=c, lw=1.8, label=f"{name} ({len(tr)} frames)")
        ax.plot(*p[0, :2], "o", color=c, ms=6)
        ax.plot(*p[-1, :2], "s", color=c, ms=5)
        fps = tr.meta.get("fps", 5.0)
        every = max(1, int(round(fps)))
        fwd = tr.T_wc[::every, :3, 2]  # camera z axis = optical axis
        ax.quiver(p[::every, 0], p[::every, 1], fwd[:, 0], fwd[:, 1], color=c, scale=25, width=0.003)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"trajectories, clearance {config.clearance} m (o start, s end)")
    if trajectories:
        ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
