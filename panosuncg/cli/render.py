"""CLI: ``panosuncg render SCENE_DIR TRAJ_DIR --out DIR`` renders one trajectory."""

from __future__ import annotations

import click

from panosuncg.render.renderer import RenderSettings

_DEFAULT = RenderSettings()


@click.command("render")
@click.argument("scene_dir", type=click.Path(exists=True, file_okay=False))
@click.argument("traj_dir", type=click.Path(exists=True, file_okay=False))
@click.option("--out", required=True, type=click.Path(file_okay=False), help="Output folder (frames go to <modality>/NNNNNN.*).")
@click.option("--height", default=_DEFAULT.height, show_default=True, type=click.IntRange(2), help="Equirect height H (width 2H; cube faces H/2).")
@click.option("--spp", default=_DEFAULT.spp, show_default=True, type=click.IntRange(1), help="Path-tracer samples per pixel.")
@click.option("--max-depth", default=_DEFAULT.max_depth, show_default=True, type=click.IntRange(1), help="Path length limit (2 = direct light only).")
@click.option("--rr-depth", default=_DEFAULT.rr_depth, show_default=True, type=click.IntRange(1), help="Path length where Russian roulette starts.")
@click.option("--light-sampling", default=_DEFAULT.light_sampling, show_default=True, type=click.Choice(["grid", "uniform"]),
              help="How a light is picked for next-event estimation: by the point's voxel, or uniformly (Mitsuba's path).")
@click.option("--cubemap", is_flag=True, help="Render six cube faces (stored as a 6w x w strip, paper face order).")
@click.option("--no-denoise", is_flag=True, help="Skip Open Image Denoise.")
@click.option("--modalities", default="rgb,depth,normal,semantic,instance", show_default=True, help="Comma-separated passes.")
@click.option("--exr", is_flag=True, help="Also write linear RGB as rgb_linear/NNNNNN.exr.")
@click.option("--seed", default=None, type=int, help="Sampler seed (default: trajectory.json's seed).")
def command(scene_dir, traj_dir, out, height, spp, max_depth, rr_depth, light_sampling, cubemap, no_denoise, modalities, exr, seed) -> None:
    """Render every pose of TRAJ_DIR/poses.txt in the scene at SCENE_DIR."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from panosuncg.geometry.poses import read_tum
    from panosuncg.render.trajectory import render_trajectory

    settings = RenderSettings(
        height=height, camera="cubemap" if cubemap else "equirect", spp=spp, max_depth=max_depth, rr_depth=rr_depth,
        light_sampling=light_sampling,
        denoise=not no_denoise, modalities=tuple(m.strip() for m in modalities.split(",") if m.strip()), rgb_exr=exr,
    )
    n = len(read_tum(f"{traj_dir}/poses.txt")[0])
    columns = (TextColumn("frames"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"), TimeRemainingColumn())
    with Progress(*columns, transient=False) as bar:
        task = bar.add_task("render", total=n, rate="")

        def tick(_i: int) -> None:
            bar.advance(task)
            t = bar.tasks[0]
            bar.update(task, rate=f"{t.completed / t.elapsed:.2f} frames/s" if t.elapsed else "")

        render_trajectory(scene_dir, traj_dir, out, settings, seed=seed, on_frame=tick)
    click.echo(f"rendered {n} frames to {out}")


COMMANDS = [command]
