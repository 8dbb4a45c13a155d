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
@click.option("--frames", "frames", default=None,
              help="Frames to render: indices and ranges of poses.txt lines, e.g. 0,5,10 or 0-9 or 0-44:4 [all].")
def command(scene_dir, traj_dir, out, height, spp, max_depth, rr_depth, light_sampling, cubemap, no_denoise, modalities, exr,
            seed, frames) -> None:
    """Render the poses of TRAJ_DIR/poses.txt (all, or --frames) in the scene at SCENE_DIR.

    OUT gets the frames, poses.txt with exactly the rendered poses (their original
    timestamps) and render.json (frames, settings, scene, seed, sha256 of every file).
    """
    from pathlib import Path

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from panosuncg.fileio import read_json, sha256_file, write_json
    from panosuncg.geometry.poses import read_tum, write_tum
    from panosuncg.render.trajectory import get_renderer, render_frames, trajectory_seed

    settings = RenderSettings(
        height=height, camera="cubemap" if cubemap else "equirect", spp=spp, max_depth=max_depth, rr_depth=rr_depth,
        light_sampling=light_sampling,
        denoise=not no_denoise, modalities=tuple(m.strip() for m in modalities.split(",") if m.strip()), rgb_exr=exr,
    )
    stamps, poses = read_tum(Path(traj_dir) / "poses.txt")
    indices = parse_frames(frames, len(poses))
    n = len(indices)
    out_p = Path(out)
    out_p.mkdir(parents=True, exist_ok=True)
    base = trajectory_seed(traj_dir) if seed is None else seed
    columns = (TextColumn("frames"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"), TimeRemainingColumn())
    with Progress(*columns, transient=False) as bar:
        task = bar.add_task("render", total=n, rate="")

        def tick(_i: int) -> None:
            bar.advance(task)
            t = bar.tasks[0]
            bar.update(task, rate=f"{t.completed / t.elapsed:.2f} frames/s" if t.elapsed else "")

        hashes = render_frames(get_renderer(scene_dir, settings), poses, out_p, indices, base, skip_existing=False,
                               on_frame=tick)
    if out_p.resolve() != Path(traj_dir).resolve():  # into the trajectory's own folder: its poses.txt stays whole
        write_tum(out_p / "poses.txt", stamps[indices], poses[indices],
                  header=f"poses rendered from {Path(traj_dir) / 'poses.txt'} (frames {_ranges(indices)})")
    meta_p = Path(traj_dir) / "trajectory.json"
    write_json(out_p / "render.json", {
        "scene": str(Path(scene_dir)), "trajectory": str(Path(traj_dir)), "frames": indices, "seed": base,
        "trajectory_meta": read_json(meta_p) if meta_p.is_file() else None,
        "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.__dict__.items()},
        "files": {**hashes, "poses.txt": sha256_file(out_p / "poses.txt")}})
    click.echo(f"rendered {n} frames to {out} (poses.txt, render.json)")


def parse_frames(spec: str | None, count: int) -> list[int]:
    """Sorted unique frame indices of ``spec`` ("0,5,10", "0-9", "0-44:4"; None: all ``count``)."""
    from panosuncg.errors import PanosuncgError

    if spec is None:
        return list(range(count))
    out: set[int] = set()
    for tok in (t.strip() for t in spec.split(",")):
        if not tok:
            continue
        try:
            rng, _, step = tok.partition(":")
            lo, _, hi = rng.partition("-")
            a, b, s = int(lo), int(hi) if hi else int(lo), int(step) if step else 1
        except ValueError:
            raise PanosuncgError(f"--frames: {tok!r} is not an index or a range like 0-9 or 0-44:4") from None
        if s < 1 or a < 0 or b < a:
            raise PanosuncgError(f"--frames: {tok!r} is not an increasing range of non-negative indices")
        if b >= count:
            raise PanosuncgError(f"--frames: {tok!r} goes beyond the trajectory's {count} poses")
        out.update(range(a, b + 1, s))
    if not out:
        raise PanosuncgError("--frames selects no frame")
    return sorted(out)


def _ranges(indices: list[int]) -> str:
    return ",".join(str(i) for i in indices) if len(indices) <= 12 else f"{indices[0]}..{indices[-1]}, {len(indices)} frames"


COMMANDS = [command]
