"""The presets shipped inside the package, read through :mod:`importlib.resources`.

``scenes/<name>.toml`` are the scene-generator presets (the top-level ``scenes/`` folder of
a checkout holds the same files as user-facing examples); ``build_<name>.toml`` are the
dataset build presets. Reading them through ``importlib.resources`` makes them work from an
installed wheel as well as from a checkout.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

__all__ = ["scene_preset_names", "scene_preset_path"]


def _scenes() -> Traversable:
    return resources.files(__name__) / "scenes"


def scene_preset_names() -> list[str]:
    """Names of the packaged scene presets, sorted."""
    return sorted(f.name.removesuffix(".toml") for f in _scenes().iterdir() if f.name.endswith(".toml"))


@contextmanager
def scene_preset_path(name: str) -> Iterator[Path]:
    """A real file path for the packaged scene preset ``name`` (a temporary copy when the
    package is zipped); raises FileNotFoundError for an unknown name."""
    if name not in scene_preset_names():  # also keeps "../x" from escaping the folder
        raise FileNotFoundError(name)
    res = _scenes() / f"{name}.toml"
    with resources.as_file(res) as path:
        yield path
