"""A/B of this tree's path tracer against another tree's, in one process.

This VM's speed drifts by 10-20 % within an hour, so two versions are compared by
rendering the same scene and pose alternately: this tree's ``FrameRenderer`` scene and
integrator ("this"), and the integrator module of ``OTHER`` (a checkout, e.g. a
``git worktree`` of an earlier commit) loaded from its file, registered under another
name and given the same light grid ("other")::

    git worktree add /tmp/prev HEAD~1
    .venv/bin/python bench/ab_integrator.py /tmp/prev --height 512 --spp 16 --rr-depth 8 --pairs 4

Scene: the ``apartment`` preset, seed 1000, at the first pose of its first trajectory (the
Cycles comparison's scene and pose). Prints each version's seconds per ``mi.render``
(after a warm-up round), the ratio per pair and the image means (the same estimator gives
the same mean).
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import time
from pathlib import Path

import numpy as np
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", help="root of the other checkout")
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--rr-depth", type=int, default=8, help="8 with --max-depth 8: no roulette")
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--name", default=None, help="record name (default ab_integrator_HEIGHT_sppN)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()

    from panosuncg import scenes
    from panosuncg.render.renderer import FrameRenderer, RenderSettings
    from panosuncg.trajectories import TrajectoryConfig, plan_trajectories

    scene = scenes.generate_scene(1000, scenes.load_preset("apartment"))
    T = plan_trajectories(scene, 1, 1000, TrajectoryConfig(frames=4, min_frames=2))[0].T_wc[0]
    d = scenes.to_mitsuba(scene)
    r = FrameRenderer(d, scenes.shape_labels(d), RenderSettings(
        height=args.height, spp=args.spp, max_depth=args.max_depth, rr_depth=args.rr_depth, denoise=False,
        modalities=("rgb",)))
    mi = r.mi
    # The other tree's integrator class: module-level in render/plugins.py (this layout), or
    # built by integrator.py's _make_class (trees before it).
    other = _load(Path(args.other) / "panosuncg/render/integrator.py", "other_integrator")
    if hasattr(other, "_make_class"):
        cls = other._make_class(mi)
    else:
        cls = _load(Path(args.other) / "panosuncg/render/plugins.py", "other_plugins").PanoPath
    mi.register_integrator("panosuncg_path_other", lambda props: cls(props))
    theirs = mi.load_dict({"type": "panosuncg_path_other", "max_depth": args.max_depth, "rr_depth": args.rr_depth})
    theirs.set_light_grid(other.light_grid(mi, r.scene))
    if hasattr(theirs, "set_surfaces"):  # a tree that has the triangle table gets it too
        from panosuncg.render.surfaces import surface_table, to_device

        theirs.set_surfaces(to_device(mi, surface_table(mi, r.scene)))
    integrators = {"this": r.scene.integrator(), "other": theirs}
    r.sensor.set_pose(T)
    times: dict[str, list[float]] = {k: [] for k in integrators}
    means = {}
    for rep in range(args.pairs + 1):
        for k, integrator in integrators.items():
            t = time.perf_counter()
            img = np.asarray(mi.render(r.scene, integrator=integrator, seed=rep, spp=args.spp))
            if rep > 0:  # round 0 traces and compiles
                times[k].append(time.perf_counter() - t)
            means[k] = float(img.mean())
    for k, v in times.items():
        print(f"{k:5s} median {np.median(v):.3f} s  runs " + " ".join(f"{x:.3f}" for x in v) + f"  image mean {means[k]:.6f}")
    ratio = np.array(times["this"]) / np.array(times["other"])
    print("this/other per pair " + " ".join(f"{x:.3f}" for x in ratio) + f"  median {np.median(ratio):.3f}")
    other_commit = subprocess.run(["git", "-C", args.other, "rev-parse", "HEAD"], capture_output=True, text=True).stdout
    write_record(
        args.name or f"ab_integrator_{args.height}_spp{args.spp}", path=args.json, parameters=vars(args),
        what=f"`mi.render` of apartment seed 1000 at {args.height}x{2 * args.height}, {args.spp} spp, {args.max_depth} "
             f"segments, roulette from {args.rr_depth}: this tree's path tracer against another checkout's, alternating",
        figures={"this_s": (float(np.median(times["this"])), "s"), "other_s": (float(np.median(times["other"])), "s"),
                 "this_over_other": (float(np.median(ratio)), "x")},
        data={"times": times, "image_means": means, "other_commit": other_commit.strip()})


def _load(path: Path, name: str):
    """Execute the module file ``path`` as module ``name`` (its own imports resolve in this tree)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


if __name__ == "__main__":
    main()
