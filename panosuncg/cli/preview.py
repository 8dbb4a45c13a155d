"""CLI: ``panosuncg preview`` and ``panosuncg export-pointcloud``."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("preview")
@click.argument("dataset", type=click.Path(exists=True, file_okay=False))
@click.option("--scene", default=None, help="Scene id (default: the first in the manifest).")
@click.option("--traj", default=None, help="Trajectory id (default: the first of the scene).")
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="Contact sheet PNG (default ./preview_<scene>_<traj>.png; never inside DATASET, whose files the manifest lists).")
@click.option("--frames", "max_frames", default=6, show_default=True, help="Frames shown in the contact sheet.")
def preview(dataset: str, scene: str | None, traj: str | None, out: str | None, max_frames: int) -> None:
    """Contact sheet of a trajectory (RGB, depth, normals, semantics) and a top-down map."""
    from panosuncg.preview import contact_sheet, first_trajectory, top_down_map

    if scene is None or traj is None:
        s, t = first_trajectory(dataset) if scene is None else (scene, None)
        scene = scene or s
        if traj is None:
            trajs = sorted(p.name for p in (Path(dataset) / scene).glob("traj_*") if p.is_dir())
            traj = t or (trajs[0] if trajs else "traj_00")
    out_path = Path(out) if out else Path(f"preview_{scene}_{traj}.png")
    contact_sheet(dataset, scene, traj, out_path, max_frames=max_frames)
    click.echo(f"contact sheet: {out_path}")
    map_path = out_path.with_name(out_path.stem + "_map.png")
    if top_down_map(dataset, scene, map_path):
        click.echo(f"top-down map:  {map_path}")


@click.command("export-pointcloud")
@click.argument("dataset", type=click.Path(exists=True, file_okay=False))
@click.option("--scene", required=True)
@click.option("--traj", required=True)
@click.option("--frames", default="0", show_default=True, help="Comma-separated frame indices to fuse, e.g. 0,4,8.")
@click.option("--stride", default=1, show_default=True, help="Keep every n-th pixel in each direction.")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Output .ply path.")
def export_pointcloud_cmd(dataset: str, scene: str, traj: str, frames: str, stride: int, out: str) -> None:
    """One or more frames' depth as a coloured point cloud (.ply) in world coordinates."""
    from panosuncg.errors import PanosuncgError
    from panosuncg.preview import export_pointcloud

    try:
        idx = [int(f) for f in frames.split(",") if f.strip()]
    except ValueError:
        raise PanosuncgError(f"--frames must be comma-separated integers, got {frames!r}") from None
    n = export_pointcloud(dataset, scene, traj, idx, out, stride=stride)
    click.echo(f"wrote {n} points from {len(idx)} frame(s) to {out}")


COMMANDS = [preview, export_pointcloud_cmd]
