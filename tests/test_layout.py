"""The package layout: data flows one way between parts, and each part says what it holds."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "panosuncg"
# Parts in pipeline order: a part may import only parts before it (and itself).
ORDER = ("scenes", "trajectories", "render", "dataset", "models", "scoring", "cli", "testing")
SHARED = {"", "config", "errors", "fileio", "geometry", "presets", "_mitsuba", "_lazy"}  # low level: no panosuncg part below
PART_OF = {"preview": "cli", "demo": "cli", "__main__": "cli"}
# Known back edges, left for the branches that own these files (issue 25).
KNOWN_BACK_EDGES: set[tuple[str, str]] = set()


def _part(module: str) -> str:
    name = module.split(".")[1] if module.count(".") else ""
    name = name if name != "__version__" else ""
    return PART_OF.get(name, name)


def _imports() -> set[tuple[str, str]]:
    """(importing module, imported module) for every panosuncg import, function-level ones
    included; ``from panosuncg.x import y`` counts as importing ``panosuncg.x``."""
    edges = set()
    for f in PKG.rglob("*.py"):
        mod = ".".join(f.relative_to(PKG.parent).with_suffix("").parts).removesuffix(".__init__")
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                targets = [node.module]
                if node.module == "panosuncg":
                    targets = [f"panosuncg.{a.name}" for a in node.names]
            else:
                continue
            edges |= {(mod, t) for t in targets if t == "panosuncg" or t.startswith("panosuncg.")}
    return edges


def test_parts_import_only_earlier_parts():
    rank = {p: i for i, p in enumerate(ORDER)}
    parts = {_part(a) for a, _ in _imports()}
    assert parts <= set(ORDER) | SHARED, f"modules outside the layout: {parts - set(ORDER) - SHARED}"
    back, shared_up = set(), set()
    for a, b in _imports():
        pa, pb = _part(a), _part(b)
        if pb in SHARED:
            continue
        if pa in SHARED:
            shared_up.add((a, b))
        elif rank[pb] > rank[pa]:
            back.add((a, b))
    assert not shared_up, f"shared modules importing parts: {sorted(shared_up)}"
    assert back == KNOWN_BACK_EDGES, (f"new back edges: {sorted(back - KNOWN_BACK_EDGES)}; "
                                      f"fixed (drop from the list): {sorted(KNOWN_BACK_EDGES - back)}")


@pytest.mark.parametrize("part", [*ORDER, "presets"])
def test_each_part_imports_alone_and_declares_its_names(part):
    code = (f"import panosuncg.{part} as m; assert m.__doc__ and m.__doc__.strip(); "
            "assert isinstance(m.__all__, list) and m.__all__; "
            "[getattr(m, n) for n in m.__all__]")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]


def test_lazy_exports_load_on_first_use_and_match_all():
    from panosuncg._lazy import lazy_exports

    ns = {"__name__": "panosuncg.geometry", "__all__": ["make_pose"]}
    getattr_, dir_ = lazy_exports(ns, {"poses": ("make_pose",)})
    assert "make_pose" not in ns and "make_pose" in dir_()
    from panosuncg.geometry.poses import make_pose

    assert getattr_("make_pose") is make_pose and ns["make_pose"] is make_pose  # cached
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        getattr_("nope")
    with pytest.raises(ImportError, match="differ"):
        lazy_exports({"__name__": "p", "__all__": ["a", "b"]}, {"m": ("a",)})
    code = "import sys, panosuncg.dataset, panosuncg.models, panosuncg.render; assert 'torch' not in sys.modules and 'mitsuba' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
