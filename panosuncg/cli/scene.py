"""CLI: ``panosuncg scene generate | export | preview | import``."""

from __future__ import annotations

from pathlib import Path

import click

from panosuncg.errors import PanosuncgError


@click.group("scene")
def command() -> None:
    """Procedural indoor scenes: generate, export, preview, import."""


@command.command("generate")
@click.option("--seed", type=click.IntRange(min=0), required=True, help="Scene seed (same seed -> same scene).")
@click.option("--preset", default=None, help="Preset name from scenes/ (default: apartment).")
@click.option("--config", "config_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A scene config TOML file instead of a preset.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Output directory (scene.json, scene.glb).")
def generate(seed: int, preset: str | None, config_file: Path | None, out: Path) -> None:
    """Generate a furnished scene and write scene.json + scene.glb."""
    import time

    from panosuncg.scenes import generate_scene, load_config, load_preset, save_scene

    if preset and config_file:
        raise PanosuncgError("give either --preset or --config, not both")
    cfg = load_config(config_file) if config_file else load_preset(preset or "apartment")
    t0 = time.perf_counter()
    scene = generate_scene(seed, cfg)
    t1 = time.perf_counter()
    save_scene(scene, out)
    s = scene.summary()
    click.echo(f"{out}: {s['rooms']} rooms ({', '.join(s['room_types'])}), {s['floor_area_m2']:.1f} m2, "
               f"{len(scene.instances())} instances, {s['triangles']} triangles; "
               f"generated in {t1 - t0:.2f} s, saved in {time.perf_counter() - t1:.2f} s")


@command.command("export")
@click.argument("scene_dir", type=click.Path(file_okay=False, exists=True, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Output file; the format follows the suffix: .glb, .ply or .obj.")
def export(scene_dir: Path, out: Path) -> None:
    """Export a scene's geometry (with labels) as glb, ply or obj."""
    from panosuncg.scenes import export_mesh, load_scene

    export_mesh(load_scene(scene_dir), out)
    click.echo(f"wrote {out}")


@command.command("preview")
@click.argument("scene_dir", type=click.Path(file_okay=False, exists=True, path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output directory (default: SCENE_DIR/preview).")
@click.option("--renders", type=click.IntRange(0, 6), default=3, show_default=True,
              help="Number of quick renders from inside rooms.")
@click.option("--spp", type=click.IntRange(1, 4096), default=16, show_default=True)
@click.option("--width", type=click.IntRange(16, 4096), default=256, show_default=True)
def preview(scene_dir: Path, out: Path | None, renders: int, spp: int, width: int) -> None:
    """Top-down floor plan PNG plus a few low-spp perspective renders."""
    from panosuncg.scenes import load_scene
    from panosuncg.scenes.preview import save_preview

    paths = save_preview(load_scene(scene_dir), out or scene_dir / "preview", renders=renders, spp=spp,
                         width=width, height=width * 3 // 4)
    for p in paths:
        click.echo(f"wrote {p}")


@command.command("import")
@click.argument("mesh_file", type=click.Path(dir_okay=False, exists=True, path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True)
@click.option("--up", type=click.Choice(["auto", "x", "y", "z", "-x", "-y", "-z"]), default="auto", show_default=True,
              help="Up direction of the file (auto: detected from the geometry, the format's convention when unclear).")
@click.option("--scale", type=float, default=None, help="Metres per file unit [detected: m, cm or mm from the storey height].")
@click.option("--floor-height", type=float, default=None,
              help="Height of the floor to use, metres in the file's frame after --up/--scale [the floor under a ceiling].")
@click.option("--light-strength", type=float, default=1.0, show_default=True,
              help="Multiplies the radiance of every light, the file's own and the added panels.")
@click.option("--sky", type=float, default=0.0, show_default=True,
              help="Radiance of a constant sky (environment) light for open scenes (atria, windows); 0: none.")
@click.option("--exposure", type=click.Choice(["auto", "file"]), default="auto", show_default=True,
              help="auto: scale the file's lights (one factor for all) to a well exposed room; file: keep their radiance.")
def import_(mesh_file: Path, out: Path, up: str, scale: float | None, floor_height: float | None,
            light_strength: float, sky: float, exposure: str) -> None:
    """Import a mesh file as a self-contained scene folder (any format trimesh reads: glb/gltf/obj/ply/...).

    Up axis, units, floor and lights are chosen from the geometry and reported; the options override.
    """
    from panosuncg.scenes import import_mesh
    from panosuncg.scenes.importer import save_imported

    scene = import_mesh(mesh_file, up=up, scale=scale, floor_height=floor_height, light_strength=light_strength,
                        sky=sky, exposure=exposure, log=lambda m: click.echo(m, err=True))
    save_imported(scene, out)
    click.echo(f"{out}: imported {len(scene.objects)} parts, {scene.summary()['triangles']} triangles")


COMMANDS = [command]
