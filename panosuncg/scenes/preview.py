"""Scene previews: a labelled top-down floor plan and quick low-spp renders from inside."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from panosuncg.fileio import atomic_path, linear_to_srgb8, write_png
from panosuncg.scenes.classes import CLASS_NAME, STRUCTURE

ROOM_COLORS = {"living_room": "#f4e3c1", "bedroom": "#d9e6f5", "kitchen": "#e3f2d5",
               "bathroom": "#d5f0f0", "office": "#eadcf2", "corridor": "#eeeeee"}


def plan_figure(scene, dpi: int = 110):
    """Matplotlib figure of the floor plan: rooms, walls, doors, windows, furniture footprints."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as MPoly
    from shapely.geometry import MultiPoint

    fig, ax = plt.subplots(figsize=(9, 9), dpi=dpi)
    for r in scene.rooms:
        ax.add_patch(MPoly(r.polygon, closed=True, fc=ROOM_COLORS.get(r.type, "#ddd"), ec="none"))
        ax.text(*r.centre, f"{r.type.replace('_', ' ')}\n{r.area:.1f} m²", ha="center", va="center",
                fontsize=8, color="#555", style="italic")
    groups: dict[int, list] = {}
    for o in scene.objects:
        if o.semantic in STRUCTURE and CLASS_NAME[o.semantic] != "wall":
            continue
        groups.setdefault(o.instance, []).append(o)
    for objs in groups.values():
        sem = objs[0].semantic
        v = np.concatenate([o.vertices for o in objs])
        if CLASS_NAME[sem] == "wall":  # draw the wall tops: the plan's cross-section
            for o in objs:
                tri = o.vertices[o.faces]
                top = tri[np.all(np.abs(tri[..., 2] - tri[..., 2].max()) < 1e-4, axis=1)] if len(tri) else tri
                for t in top:
                    ax.add_patch(MPoly(t[:, :2], closed=True, fc="#333", ec="#333", lw=0.3))
            continue
        hull = MultiPoint(v[:, :2]).convex_hull
        if hull.geom_type != "Polygon":
            continue
        ax.add_patch(MPoly(np.asarray(hull.exterior.coords), closed=True, fc="none", ec="#b5442c", lw=0.8))
        c = hull.centroid
        if hull.area > 0.06:
            ax.text(c.x, c.y, CLASS_NAME[sem], ha="center", va="center", fontsize=5.5, color="#8a2a14")
    t = scene.wall_thickness or 0.1
    for d in scene.doors:
        a = np.array([1.0, 0.0]) if d.axis == 0 else np.array([0.0, 1.0])
        c = np.asarray(d.center)
        p, q = c - a * d.width / 2, c + a * d.width / 2
        ax.plot([p[0], q[0]], [p[1], q[1]], color="#2a9d3a" if d.rooms[1] >= 0 else "#e07b00", lw=4, solid_capstyle="butt")
    for w in scene.windows:
        a = np.array([1.0, 0.0]) if w.axis == 0 else np.array([0.0, 1.0])
        c = np.asarray(w.center)
        p, q = c - a * w.width / 2, c + a * w.width / 2
        ax.plot([p[0], q[0]], [p[1], q[1]], color="#2b7bd8", lw=max(2.0, t * 30), solid_capstyle="butt")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.05)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    seed = scene.meta.get("seed", "")
    ax.set_title(f"{scene.meta.get('config', {}).get('name', 'scene')} seed {seed}: green = doors, "
                 f"orange = entrance, blue = windows", fontsize=9)
    return fig


def save_plan(scene, path: str | os.PathLike) -> None:
    """Write the floor plan PNG atomically."""
    import matplotlib.pyplot as plt

    fig = plan_figure(scene)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
    plt.close(fig)


def room_views(scene, count: int = 3) -> list[tuple[np.ndarray, np.ndarray]]:
    """Camera (origin, target) pairs at 1.5 m height in the first ``count`` rooms' free centres."""
    out = []
    for r in scene.rooms[:count]:
        c = np.array([*r.centre, 1.5])
        poly = np.asarray(r.interior)
        far = poly[np.argmax(np.linalg.norm(poly - c[:2], axis=1))]
        out.append((c, np.array([far[0], far[1], 1.2])))
    return out


def render_view(scene, origin, target, width: int = 192, height: int = 144, spp: int = 16,
                fov: float = 90.0, mitsuba_dict: dict | None = None) -> np.ndarray:
    """Quick perspective render (path tracer, default settings) -> uint8 sRGB [H, W, 3]."""
    from panosuncg._mitsuba import mitsuba
    from panosuncg.scenes.mitsuba import to_mitsuba

    mi = mitsuba()
    d = dict(mitsuba_dict or to_mitsuba(scene))
    d["sensor"] = {"type": "perspective", "fov": fov,
                   "to_world": mi.ScalarTransform4f().look_at(origin=list(map(float, origin)),
                                                             target=list(map(float, target)), up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": spp}}
    d["integrator"] = {"type": "path"}
    img = np.asarray(mi.render(mi.load_dict(d), seed=0))[..., :3]
    return linear_to_srgb8(img)


def save_preview(scene, out_dir: str | os.PathLike, renders: int = 3, spp: int = 16,
                 width: int = 192, height: int = 144) -> list[Path]:
    """Write ``plan.png`` and ``view_<k>.png`` renders into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "plan.png"]
    save_plan(scene, paths[0])
    if renders:
        from panosuncg.scenes.mitsuba import to_mitsuba

        md = to_mitsuba(scene)
        for k, (o, t) in enumerate(room_views(scene, renders)):
            p = out / f"view_{k}.png"
            write_png(p, render_view(scene, o, t, width, height, spp, mitsuba_dict=md))
            paths.append(p)
    return paths
