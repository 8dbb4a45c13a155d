"""Material slots and physical finishes: every slot string resolves, deterministically, to a
family with a Mitsuba-loadable BSDF; finishes vary with the seed; textures stay seeded."""

from __future__ import annotations

import numpy as np
import pytest

from panosuncg._mitsuba import mitsuba
from panosuncg.scenes.materials import (
    RECIPES,
    Family,
    MaterialLibrary,
    Slot,
    slot_family,
    slot_spec,
)
from panosuncg.scenes.mitsuba import _bsdf_dict


@pytest.mark.parametrize(("slot", "cls", "family"), [
    ("metal", None, Family.METAL), ("wall_3", None, Family.WALL), ("floor_0", None, Family.FLOOR),
    ("rug_b", None, Family.RUG), ("painting_2", None, Family.PAINTING), ("chair_leg_metal", "chair", Family.METAL),
    ("sofa_cushion", "sofa", Family.FABRIC), ("lamp_shade", "lamp", Family.LAMPSHADE), ("glass-top", None, Family.GLASS),
    ("oak_veneer", None, Family.WOOD), ("legs", "table", Family.WOOD), ("legs", "lamp", Family.METAL),
    ("zzz", None, Family.PLASTIC), ("", None, Family.PLASTIC),
])
def test_slot_family_by_name_keyword_class_then_plastic(slot, cls, family):
    assert slot_family(slot, cls) == family


def test_every_family_has_a_recipe_and_slots_resolve_to_their_spec():
    assert set(RECIPES) == set(Family)
    for slot in Slot:
        assert slot_family(slot.value) == slot.spec.family and slot_spec(slot.value) is slot.spec
    assert slot_spec("oak_dark").dark and slot_spec("white_lacquer").white and slot_spec("tap_brass").small
    lib = MaterialLibrary(3, 64, 0.6)
    small, large = lib.materials[lib.get(Slot.METAL)], lib.materials[lib.get(Slot.WOOD_LIGHT)]
    assert small.texture.shape[0] == 32 and large.texture.shape[0] == 64
    light, dark = (lib.materials[lib.get(s)].color for s in (Slot.WOOD_LIGHT, Slot.WOOD_DARK))
    assert sum(light) > sum(dark)  # the scene's two wood tones


def test_every_slot_makes_a_loadable_material_and_unknown_slots_never_fail():
    mi = mitsuba()
    lib = MaterialLibrary(11, 32, 0.6)
    slots = [*Slot, "wall_0", "floor_1", "fabric_z", "chair_leg_metal", "cushion_b",
             "mystery", "handle_brass", "tv_glass", "lampshade_2"]
    for slot in slots:
        m = lib.materials[lib.get(slot, "dining_room", cls="clutter")]
        assert m.name == slot and m.family == str(slot_family(slot, "clutter"))
        assert m.kind in ("diffuse", "roughplastic", "roughconductor")
        assert m.texture is None or (m.texture.dtype == np.uint8 and m.texture.ndim == 3)
        mi.load_dict(_bsdf_dict(mi, m))  # Mitsuba accepts the kind, alpha, ior and conductor
    assert len({id(m) for m in lib.materials}) == len(slots)
    assert lib.get("mystery") == lib.get("mystery", "bedroom", cls="bed")  # created once


def test_finishes_are_physical_and_seeded():
    fams: dict[str, list] = {}
    for seed in range(40):
        lib = MaterialLibrary(seed, 32, 0.6)
        for slot in ("metal", "paint", "ceramic", "fabric_a", "painting_0", "wood_light"):
            m = lib.materials[lib.get(slot)]
            fams.setdefault(slot, []).append((m.kind, m.roughness, m.conductor, m.ior))
    assert {k for k, *_ in fams["metal"]} == {"roughconductor"}
    assert len({c for *_, c, _ in fams["metal"]}) >= 3  # several metals across scenes
    assert {k for k, *_ in fams["fabric_a"]} == {"diffuse"}
    for slot, (lo, hi) in {"paint": (0.12, 0.45), "ceramic": (0.02, 0.08)}.items():
        r = np.array([a for k, a, *_ in fams[slot]])
        assert {k for k, *_ in fams[slot]} == {"roughplastic"} and lo <= r.min() and r.max() <= hi and r.std() > 0
    kinds = [k for k, *_ in fams["painting_0"]]
    assert 0 < kinds.count("roughplastic") < len(kinds)  # some prints behind glass, some matte canvas
    wood = [k for k, *_ in fams["wood_light"]]
    assert 0 < wood.count("diffuse") < wood.count("roughplastic")  # mostly varnished


def test_textures_do_not_depend_on_request_order():
    a, b = MaterialLibrary(5, 32, 0.6), MaterialLibrary(5, 32, 0.6)
    order = ["metal", "wall_0", "cushion", "wood_dark"]
    for s in order:
        a.get(s, "bedroom")
    for s in reversed(order):
        b.get(s, "bedroom")
    for s in order:
        ma, mb = a.materials[a.get(s)], b.materials[b.get(s)]
        assert (ma.kind, ma.roughness, ma.conductor) == (mb.kind, mb.roughness, mb.conductor)
        np.testing.assert_array_equal(ma.texture, mb.texture)
