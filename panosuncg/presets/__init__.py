"""The presets shipped inside the package, read through :mod:`importlib.resources`.

Three families (:class:`panosuncg.config.Presets`), each a folder of TOML files:

- :data:`SCENES`: ``presets/scenes/<name>.toml``, scene-generator presets (the top-level
  ``scenes/`` folder of a checkout holds the same files as user-facing examples);
- :data:`BUILDS`: ``presets/build_<name>.toml``, dataset build presets;
- :data:`TRAINING`: ``configs/<name>.toml`` (and ``configs/ablations/<name>.toml``),
  training configurations.

Reading them through ``importlib.resources`` makes them work from an installed wheel as
well as from a checkout.
"""

from __future__ import annotations

from panosuncg.config import Presets

__all__ = ["SCENES", "BUILDS", "TRAINING", "FAMILIES"]

SCENES = Presets("scene preset", "presets/scenes")
BUILDS = Presets("build preset", "presets", prefix="build_")
TRAINING = Presets("training config", "configs", nested=True)
FAMILIES = (SCENES, BUILDS, TRAINING)
