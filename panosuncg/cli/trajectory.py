"""CLI: ``panosuncg trajectory plan`` and ``panosuncg trajectory validate``."""

from __future__ import annotations

from pathlib import Path

import click

from panosuncg.errors import PanosuncgError


def _load_config(path: str | None, overrides: dict):
    """TrajectoryConfig from a TOML or JSON file (its fields, optionally under ``[trajectory]``;
    ``extends`` a path) and the command line's options (None: not given)."""
    from panosuncg.config import read, validate
    from panosuncg.trajectories import TrajectoryConfig

    data, origins, source = {}, {}, None
    if path:
        data, origins, source, _ = read(Path(path), None)
        if isinstance(data.get("trajectory"), dict):
            data = data["trajectory"]
            origins = {k[1:]: s for k, s in origins.items() if k[0] == "trajectory" and k[1:]}
    data = {**data, **{k: v for k, v in overrides.items() if v is not None}}
    return validate(TrajectoryConfig, data, source, origins=origins)


@click.group("trajectory")
def command() -> None:
    """Plan camera trajectories in a scene, or check one against its geometry."""


@command.command("plan")
@click.argument("scene_dir", type=click.Path(exists=True))
@click.option("--count", default=5, show_default=True, help="trajectories to plan (ignored with --waypoints)")
@click.option("--seed", default=0, show_default=True, help="same seed, same trajectories")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="output directory")
@click.option("--waypoints", multiple=True, type=click.Path(exists=True, dir_okay=False),
              help="hand-authored waypoints file (JSON or CSV), repeatable; one trajectory each")
@click.option("--config", "config_path", type=click.Path(exists=True, dir_okay=False),
              help="TrajectoryConfig fields as JSON or TOML (optionally under [trajectory])")
@click.option("--frames", type=int, help="target frames per trajectory [45]")
@click.option("--min-frames", type=int, help="shortest trajectory accepted [10, at most --frames]")
@click.option("--fps", type=float, help="frame rate [5]")
@click.option("--speed", type=float, help="walking speed, m/s [0.5]")
@click.option("--clearance", type=float, help="minimum distance to geometry, m [0.35]")
@click.option("--orientation", type=click.Choice(["heading", "fixed", "handheld"]), help="orientation model [heading]")
@click.option("--noise-scale", type=float, help="multiplier of the IMU biases [1]")
@click.option("--imu/--no-imu", default=None, help="also write imu.csv [no]")
@click.option("--plot/--no-plot", default=True, show_default=True, help="write trajectories.png")
def plan(scene_dir, count, seed, out, waypoints, config_path, frames, min_frames, fps, speed, clearance,
         orientation, noise_scale, imu, plot) -> None:
    """Plan trajectories in SCENE_DIR (a scene directory or a mesh file) into OUT/traj_NN/."""
    from panosuncg.trajectories import Planner, from_waypoints, plot_trajectories, save_trajectory
    from panosuncg.trajectories._mesh import as_mesh

    cfg = _load_config(config_path, {"frames": frames, "min_frames": min_frames, "fps": fps, "speed": speed, "clearance": clearance,
                                     "orientation": orientation, "noise_scale": noise_scale, "imu": imu})
    import time

    from panosuncg.trajectories.planner import PLAN_TRIANGLES, simplify_for_planning

    def say(msg: str) -> None:
        click.echo(msg, err=True)

    t0 = time.perf_counter()
    full, scene_id = as_mesh(scene_dir)
    say(f"scene: {len(full.faces):,} triangles ({time.perf_counter() - t0:.1f} s)")
    mesh, err = simplify_for_planning(full)
    if err:
        cfg = cfg.model_copy(update={"clearance": cfg.clearance + err})
        say(f"planning on a simplified copy: {len(mesh.faces):,} triangles (vertices merged within {err * 100:.1f} cm; "
            f"the limit is {PLAN_TRIANGLES:,}); clearance raised by that to {cfg.clearance:.3f} m")
    t0 = time.perf_counter()
    planner = Planner(mesh, cfg)
    say(f"free space: {planner.fs.shape[0]} x {planner.fs.shape[1]} cells of {planner.fs.cell:g} m "
        f"({time.perf_counter() - t0:.1f} s)")
    if waypoints:
        trajs = [from_waypoints(p, mesh, cfg, seed=seed, index=k, free_space=planner.fs)
                 for k, p in enumerate(waypoints)]
    else:
        trajs = planner.plan(count, seed, scene_id,
                             on_trajectory=lambda k, t: say(f"planned trajectory {k + 1}/{count}: {len(t)} frames"))
    out_p = Path(out)
    names = [f"traj_{k:02d}" for k in range(len(trajs))]
    for name, traj in zip(names, trajs, strict=True):
        save_trajectory(traj, out_p / name)
        for w in traj.meta.get("warnings", []):
            click.echo(f"warning: {w}", err=True)
        click.echo(f"{name}: {len(traj)} frames, {traj.meta['length_m']:.2f} m, "
                   f"min clearance {traj.meta['planner']['min_clearance_m']:.3f} m")
    if plot:
        plot_trajectories(mesh, trajs, out_p / "trajectories.png", cfg, planner.fs, names)
    click.echo(f"wrote {len(trajs)} trajectories to {out_p}")


@command.command("validate")
@click.argument("scene_dir", type=click.Path(exists=True))
@click.argument("traj", type=click.Path(exists=True))
@click.option("--clearance", type=float, default=None,
              help="required clearance, m [the trajectory's own, else 0.35]")
def validate(scene_dir, traj, clearance) -> None:
    """Check TRAJ (a trajectory directory or a TUM file) against SCENE_DIR's geometry.

    Prints every violating frame with its index and clearance; exits 1 if there are any.
    """
    from panosuncg.fileio import read_json
    from panosuncg.geometry.poses import read_tum
    from panosuncg.trajectories import TrajectoryConfig, validate_trajectory
    from panosuncg.trajectories._mesh import as_mesh

    p = Path(traj)
    tum = p / "poses.txt" if p.is_dir() else p
    if clearance is None:
        meta = p / "trajectory.json"
        cfg = read_json(meta).get("config", {}) if meta.is_file() else {}
        clearance = float(cfg.get("clearance", TrajectoryConfig().clearance))
    _, T_wc = read_tum(tum)
    mesh, _ = as_mesh(scene_dir)
    violations = validate_trajectory(mesh, T_wc, clearance)
    for v in violations:
        click.echo(f"frame {v.frame}: {v.reason}, clearance {v.clearance_m:.3f} m (required {clearance} m)")
    if violations:
        raise PanosuncgError(f"{len(violations)} of {len(T_wc)} frames violate the {clearance} m clearance", tum)
    click.echo(f"ok: all {len(T_wc)} frames keep {clearance} m clearance, no segment crosses geometry")


COMMANDS = [command]
