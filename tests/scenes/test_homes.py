"""Homes at real scale (issue 27): plan sizes and programs, openings, furnishing by function,
part meshes, and trajectory planning in the new houses."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import trimesh
from shapely.geometry import Point, Polygon, box

from panosuncg.errors import PanosuncgError
from panosuncg.scenes import CLASS_ID, generate_scene, load_preset
from panosuncg.scenes.classes import STRUCTURE
from panosuncg.scenes.config import config_from_dict
from panosuncg.scenes.furniture.parts import bevel_box, cushion
from panosuncg.scenes.layout import HOME_ROOM_RANGE, OPEN_WIDTH, generate_plan
from panosuncg.trajectories.planner import plan_trajectories


@pytest.fixture(scope="module")
def plans():
    cfg = load_preset("apartment").layout
    return cfg, [generate_plan(np.random.Generator(np.random.PCG64([seed, 0])), cfg) for seed in range(40)]


@pytest.fixture(scope="module")
def homes():
    return [generate_scene(seed) for seed in (2, 11)]


def test_plans_have_real_sizes(plans):
    cfg, plans = plans
    counts = set()
    for p in plans:
        counts.add(len(p.rooms))
        assert cfg.rooms[0] <= len(p.rooms) <= cfg.rooms[1]
        assert cfg.floor_area[0] <= sum(r.area for r in p.rooms) <= cfg.floor_area[1]
        assert cfg.ceiling_height[0] <= p.height <= cfg.ceiling_height[1]
        for r in p.rooms:
            lo, hi = HOME_ROOM_RANGE.get(r.type, (0.0, np.inf))
            assert lo <= r.area <= hi, (r.type, r.area)
        types = [r.type for r in p.rooms]
        assert {"living_room", "kitchen", "bedroom", "bathroom"} <= set(types)
        assert ("corridor" in types) == (len(types) >= 5)
    assert len(counts) >= 5 and max(counts) == 10 and min(counts) == 4


def test_doors_connect_every_room_and_private_rooms_open_onto_the_hall(plans):
    _, plans = plans
    open_plan = 0
    for p in plans:
        g = nx.Graph()
        g.add_nodes_from(range(len(p.rooms)))
        g.add_edges_from(d.rooms for d in p.doors if d.rooms[1] >= 0)
        assert nx.is_connected(g)
        assert sum(d.rooms[1] < 0 for d in p.doors) == 1  # one entrance
        hall = next((r.index for r in p.rooms if r.type == "corridor"), None)
        living = next(r.index for r in p.rooms if r.type == "living_room")
        for r in p.rooms:
            if r.type in ("bedroom", "bathroom", "office"):
                assert set(g.neighbors(r.index)) & {hall, living}, r.type
        wide = [d for d in p.doors if d.width > OPEN_WIDTH]
        assert all(set(d.rooms) == {living, next(r.index for r in p.rooms if r.type == "kitchen")} for d in wide)
        open_plan += bool(wide)
        assert all(d.width >= 0.9 and d.height >= 2.0 for d in p.doors)
    assert 0.3 * len(plans) <= open_plan <= 0.9 * len(plans)


def test_impossible_floor_area_is_one_clear_error():
    cfg = config_from_dict({"layout": {"rooms": [6, 6], "floor_area": [400.0, 500.0]}}).layout
    with pytest.raises(PanosuncgError, match="no floor plan of 400-500 m\\^2"):
        generate_plan(np.random.Generator(np.random.PCG64([0, 0])), cfg)


def test_full_height_opening_leaves_no_wall_above_it(homes):
    for scene in homes:
        walls = trimesh.util.concatenate([trimesh.Trimesh(o.vertices, o.faces) for o in scene.objects
                                          if o.semantic == CLASS_ID["wall"]])
        caster = trimesh.ray.ray_pyembree.RayMeshIntersector(walls)

        def hits_within(p: np.ndarray, n: np.ndarray, dist: float, caster=caster) -> bool:
            loc, _, _ = caster.intersects_location(p[None], n[None], multiple_hits=False)
            return bool(len(loc)) and float(np.linalg.norm(loc[0] - p)) < dist

        H = scene.rooms[0].ceiling_height
        for d in scene.doors:
            n = np.array([0.0, 1.0, 0.0]) if d.axis == 0 else np.array([1.0, 0.0, 0.0])
            through = np.array([*d.center, min(d.height, H) - 0.02]) - n * 0.5
            assert not hits_within(through, n, 1.0), d  # through the opening, up to its top
            if d.height < H - 0.1:
                assert hits_within(np.array([*d.center, d.height + 0.05]) - n * 0.5, n, 1.0), d  # the header


def test_rooms_furnished_by_function(homes):
    need = {"bedroom": "bed", "kitchen": "counter", "living_room": "sofa", "bathroom": "toilet", "office": "desk"}
    for scene in homes:
        furniture = {o.instance for o in scene.objects if o.semantic not in STRUCTURE}
        assert len(furniture) >= 8 * len(scene.rooms)
        assert scene.summary()["triangles"] >= 15000
        fp = {}
        for o in scene.objects:
            if o.semantic not in STRUCTURE:
                lo, hi = o.vertices.min(0), o.vertices.max(0)
                a = fp.get(o.instance, (o.semantic, lo, hi))
                fp[o.instance] = (o.semantic, np.minimum(a[1], lo), np.maximum(a[2], hi))
        for room in scene.rooms:
            poly = Polygon(room.interior)
            mine = [v for v in fp.values() if poly.contains(Point(((v[1] + v[2]) / 2)[:2]))]
            if room.type in need:
                assert CLASS_ID[need[room.type]] in {s for s, _, _ in mine}, room.type
        beds = [v for v in fp.values() if v[0] == CLASS_ID["bed"]]
        stands = [box(*v[1][:2], *v[2][:2]) for v in fp.values() if v[0] == CLASS_ID["nightstand"]]
        assert any(any(box(*b[1][:2], *b[2][:2]).distance(s) < 0.1 for s in stands) for b in beds)
        for t in (v for v in fp.values() if v[0] == CLASS_ID["table"] and v[2][2] > 0.7):  # dining tables
            tb = box(*t[1][:2], *t[2][:2])
            chairs = [v for v in fp.values() if v[0] == CLASS_ID["chair"] and box(*v[1][:2], *v[2][:2]).distance(tb) < 0.1]
            assert len(chairs) >= 2


def test_bevelled_boxes_and_cushions_are_closed_and_fill_their_box():
    for lo, hi, r in (((0, 0, 0), (1.0, 0.5, 0.3), 0.05), ((0, 0, 0), (0.4, 0.02, 0.6), 0.01)):
        m = trimesh.Trimesh(*bevel_box(lo, hi, r))
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0
        np.testing.assert_allclose(m.bounds, [lo, hi], atol=1e-12)
        assert m.volume < np.prod(np.subtract(hi, lo))  # the edges are cut
    c = trimesh.Trimesh(*cushion(0, 0, 0, 0.5, 0.4, 0.15))
    assert c.is_watertight and c.volume > 0.7 * 0.5 * 0.4 * 0.15
    np.testing.assert_allclose(c.bounds, [[0, 0, 0], [0.5, 0.4, 0.15]], atol=1e-9)


def test_items_take_their_sizes_from_the_dimension_tables():
    from panosuncg.scenes.furniture import items
    from panosuncg.scenes.furniture.dimensions import CABINETS, SIZES, TABLES
    from panosuncg.scenes.materials import Slot

    wood = Slot.WOOD_LIGHT
    builders = [(SIZES["nightstand"], lambda r: items.nightstand(r, wood), 0.0),
                (SIZES["wardrobe"], lambda r: items.wardrobe(r, wood), 0.0),
                (SIZES["desk"], lambda r: items.desk(r, wood), 0.0), (SIZES["refrigerator"], items.refrigerator, 0.0),
                (SIZES["bathtub"], items.bathtub, 0.2),  # its tap stands 0.2 m above the rim
                *[(TABLES[k], lambda r, k=k: items.table(r, k, wood), 0.0) for k in TABLES],
                *[(CABINETS[k], lambda r, k=k: items.cabinet(r, k, wood), 0.0) for k in CABINETS]]
    for size, build, above in builders:
        for seed in range(6):
            lo, hi = build(np.random.default_rng(seed)).bounds()
            w, _, h = hi - lo
            assert size.width.lo - 1e-9 <= w <= size.width.hi + 0.03, (size, w)  # + a top's overhang
            assert size.height.lo + above - 1e-9 <= h <= size.height.hi + above + 1e-9, (size, h)
    w, d, h = SIZES["desk"].draw(np.random.default_rng(1))
    r = np.random.default_rng(1)
    assert (w, d, h) == (r.uniform(1.0, 1.6), r.uniform(0.6, 0.75), r.uniform(0.72, 0.76))  # drawn w, d, h in order



def test_small_items_follow_their_dimension_records(monkeypatch):
    """Sofas, screens, pictures, rugs, lamps and books are sized by their records in
    ``dimensions``: pinning a record's ranges pins the built item's size."""
    from dataclasses import replace

    from panosuncg.scenes.furniture import dimensions as dims
    from panosuncg.scenes.furniture import items
    from panosuncg.scenes.materials import Slot

    fixed = dims.Fixed
    sofa = replace(dims.SOFAS["regular"], arm=fixed(0.15), seat_width=fixed(0.6), depth=fixed(0.9),
                   seat_height=fixed(0.4), back_height=fixed(0.8), arm_height=fixed(0.55),
                   leg_height=fixed(0.1))  # throw cushions reach 0.4 + 0.38 m, below the back
    monkeypatch.setitem(items.SOFAS, "regular", sofa)
    monkeypatch.setitem(items.SCREENS, "monitor", replace(dims.SCREENS["monitor"], width=fixed(0.5), aspect=fixed(0.6),
                                                          lift=fixed(0.1)))
    monkeypatch.setattr(items, "PICTURE", replace(dims.PICTURE, width=fixed(0.7), height=fixed(0.4)))
    monkeypatch.setattr(items, "RUG", dims.RUG.__class__(fixed(2.0), fixed(1.5)))
    monkeypatch.setattr(items, "FLOOR_LAMP", replace(dims.FLOOR_LAMP, pole=fixed(1.5), shade_height=fixed(0.3)))
    monkeypatch.setattr(items, "BOOK", dims.Size(fixed(0.2), fixed(0.15), fixed(0.03)))
    for seed in range(4):
        lo, hi = items.sofa(np.random.default_rng(seed), 3, Slot.FABRIC_A).bounds()
        np.testing.assert_allclose([hi[0] - lo[0], hi[1] - lo[1], hi[2]], [3 * 0.6 + 2 * 0.15, 0.9, 0.8], atol=1e-9)
        for build, width, top in ((items.monitor, 0.5, 0.1 + 0.5 * 0.6),
                                  (lambda g: items.picture(g, Slot.PAINT), 0.7, 0.4),
                                  (items.rug, 2.0, 0.009),
                                  (items.floor_lamp, None, 1.5 + 0.3)):
            lo, hi = build(np.random.default_rng(seed)).bounds()
            assert width is None or abs(hi[0] - lo[0] - width) < 1e-9, (build, hi - lo)
            assert abs(hi[2] - top) < 1e-9, (build, hi)
    books = [it for it in (items.clutter(np.random.default_rng(s)) for s in range(40)) if it.cls == "book"]
    assert books
    for it in books:
        lo, hi = it.bounds()
        assert abs(hi[1] - lo[1] - 0.15) < 1e-9
    assert dims.Fixed(0.3).draw(np.random.default_rng(0)) == 0.3


def test_trajectories_plan_in_a_large_home():
    """(bench/bench_scenes.py --depth plans the paper build's 5 per scene in 100 homes.)"""
    scene = generate_scene(7)  # 10 rooms
    assert len(scene.rooms) == 10
    trajs = plan_trajectories(scene, 2, 7)
    assert len(trajs) == 2 and all(t.meta["planner"]["min_clearance_m"] >= 0.35 for t in trajs)


def test_windows_open_to_the_outside_only():
    """Apartment seed 109 and large seed 51 once put a window in an inner wall, which crashed
    their window views; every window now has the building on one side only."""
    from shapely.ops import unary_union

    from panosuncg.scenes import layout

    for preset, seed in (("apartment", 109), ("large", 51)):
        plan = layout.generate_plan(np.random.Generator(np.random.PCG64([seed, 0])), load_preset(preset).layout)
        footprint = unary_union(plan.polygons())
        for w in plan.windows:
            c, n = np.asarray(w.center), np.asarray(w.normal)
            assert footprint.contains(Point(c - 0.2 * n)) and not footprint.contains(Point(c + 0.2 * n)), (preset, seed, w)


def test_window_view_with_another_wing_just_outside():
    """A wing 0.3 m outside the window hides the usual far panel: the panel sits just
    outside the opening instead, facing the room."""
    from panosuncg.scenes import layout
    from panosuncg.scenes.model import Room, Window

    def room(i, x0, y0, x1, y1):
        sq = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        return Room(i, "bedroom", sq, sq, 2.6, ((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0) * (y1 - y0))

    w = Window(0, (4.0, 2.0), 1, 1.0, 0.9, 2.1, (1.0, 0.0))
    plan = layout.Plan([room(0, 0, 0, 4, 4), room(1, 4.3, -6, 9, 10)], [], [w], 0.2, 2.6)
    v, f = layout.window_view(plan, w)
    np.testing.assert_allclose(v[:, 0], 4.0 + 0.1 + 0.01)  # just beyond the wall's outer face
    assert v[:, 1].min() < 1.5 and v[:, 1].max() > 2.5 and v[:, 2].min() < 0.9 and v[:, 2].max() > 2.1
    normal = np.cross(v[f[0, 1]] - v[f[0, 0]], v[f[0, 2]] - v[f[0, 0]])
    assert normal[0] < 0  # towards the room
