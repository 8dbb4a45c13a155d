"""Dataset build configuration: a validated TOML file or a shipped preset.

Presets live in ``panosuncg/presets/build_<name>.toml`` (``tiny``, ``small``, ``paper``,
``panosuncg``). ``CONFIG`` on the command line is a preset name or a TOML path, read by
:mod:`panosuncg.config` (``extends = "tiny"`` starts from a preset). Unknown keys (in the
nested tables too), wrong types (strictly: ``height = "64"`` or ``spp = 1e9`` is not an
integer) and values outside the ranges below raise one :class:`PanosuncgError`,
``<file>: <dotted.key>: <problem>``; :func:`panosuncg.dataset.build.estimate` then checks
memory and disk before anything is written. Example::

    name = "tiny"
    [scenes]            # scene i (0-based) has seed `seed + i` and id scene_{seed+i:05d}
    preset = "tiny"     # a scene preset (scenes/*.toml); `params` overrides its SceneConfig fields
    count = 3           # or, instead of preset and count, your own meshes (relative to this file):
    seed = 0            # files = ["scans/", "flat.glb"]; import_params = { up = "y" }
    [splits]            # scene counts, in scene order: first train, then val, then test
    train = 2
    val = 0
    test = 1
    [trajectories]      # `params` are TrajectoryConfig fields (frames, fps, speed, ...)
    count = 1
    noise_scale = 1.0
    params = { frames = 8 }
    [render]            # RenderSettings fields
    height = 64
    spp = 8
    [compute]
    chunk_frames = 8
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

from pydantic import Field, Strict, model_validator

from panosuncg.config import ConfigModel, load, merge, options_of, overrides_of, validate
from panosuncg.errors import PanosuncgError
from panosuncg.presets import BUILDS
from panosuncg.render.renderer import RenderSettings
from panosuncg.scenes.config import SceneConfig, load_preset
from panosuncg.scenes.importer import import_mesh
from panosuncg.trajectories.config import TrajectoryConfig

PRESETS = tuple(BUILDS.names())

# Upper limits of a build (see also RenderSettings): far beyond any dataset this project
# makes, low enough that a typo (an extra digit) is refused at once rather than after hours
# or by the OOM killer.
MAX_SCENES = 100_000
MAX_TRAJECTORIES = 1000
MAX_FRAMES = 100_000
MAX_NOISE_SCALE = 100.0
Int = Annotated[int, Strict()]  # integers only: no "64", no 64.0, no true

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
SceneOverrides = overrides_of(SceneConfig)
TrajectoryOverrides = overrides_of(TrajectoryConfig)
ImportOptions = options_of(import_mesh, exclude=("log",))


class ScenesSection(ConfigModel):
    """Which scenes: ``count`` scenes of a scene preset with seeds ``seed .. seed+count-1``
    (``params``: overrides of the preset's :class:`~panosuncg.scenes.SceneConfig` fields),
    or, with ``files``, the user's own: mesh files, imported scene folders (``scene import``),
    or folders of either (sorted by name); ``count`` is then their number, scene i is
    ``files[i]`` and ``import_params`` are :func:`panosuncg.scenes.import_mesh` options."""

    preset: str = "studio"
    count: Annotated[Int, Field(ge=1, le=MAX_SCENES)] = 1
    seed: Annotated[Int, Field(ge=0, lt=2**31)] = 0
    params: SceneOverrides = SceneOverrides()  # type: ignore[valid-type]
    files: tuple[str, ...] = ()
    import_params: ImportOptions = ImportOptions()  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _expand_files(self) -> ScenesSection:
        # An after-validator: a before-validator would hand the nested tables on as Python
        # objects, which strict validation of a file's arrays as tuples refuses.
        if not self.files:
            return self
        found: list[str] = []
        for entry in self.files:
            p = Path(entry)
            if p.is_file() and p.suffix.lower() in MESH_SUFFIXES or (p / "scene.json").is_file():
                found.append(str(p.resolve()))
            elif p.is_dir():
                inner = [q for q in sorted(p.iterdir()) if (q.is_file() and q.suffix.lower() in MESH_SUFFIXES)
                         or (q / "scene.json").is_file()]
                if not inner:
                    raise ValueError(f"{entry}: no mesh files ({', '.join(MESH_SUFFIXES)}) or scene folders in it")
                found += [str(q.resolve()) for q in inner]
            else:
                raise ValueError(f"{entry}: no such mesh file or folder")
        if "count" in self.model_fields_set and self.count != len(found):
            raise ValueError(f"count = {self.count} but files name {len(found)} scenes (leave count out)")
        object.__setattr__(self, "files", tuple(found))  # frozen; still being validated
        object.__setattr__(self, "count", len(found))
        return self


class SplitsSection(ConfigModel):
    """Scene counts per split (sum = scenes.count); assigned in scene order."""

    train: Annotated[Int, Field(ge=0)] = 1
    val: Annotated[Int, Field(ge=0)] = 0
    test: Annotated[Int, Field(ge=0)] = 0


class TrajectoriesSection(ConfigModel):
    """``count`` trajectories per scene; ``params`` are planner fields (TrajectoryConfig)."""

    count: Annotated[Int, Field(ge=1, le=MAX_TRAJECTORIES)] = 1
    noise_scale: Annotated[float, Strict(), Field(ge=0, le=MAX_NOISE_SCALE, allow_inf_nan=False)] = 1.0
    params: TrajectoryOverrides = TrajectoryOverrides()  # type: ignore[valid-type]


class ComputeSection(ConfigModel):
    """Task granularity and retries (they do not change the output)."""

    chunk_frames: Annotated[Int, Field(ge=1, le=MAX_FRAMES)] = 16
    retries: Annotated[Int, Field(ge=0, le=100)] = 2


class BuildConfig(ConfigModel):
    """Everything that defines a dataset build (stored in ``dataset.json``)."""

    name: str = "custom"
    scenes: ScenesSection = ScenesSection()
    splits: SplitsSection = SplitsSection()
    trajectories: TrajectoriesSection = TrajectoriesSection()
    render: RenderSettings = RenderSettings()
    compute: ComputeSection = ComputeSection()

    @model_validator(mode="after")
    def _check(self) -> BuildConfig:
        s = self.splits
        if s.train + s.val + s.test != self.scenes.count:
            raise ValueError(
                f"splits train + val + test = {s.train + s.val + s.test} must equal scenes.count = {self.scenes.count}"
            )
        self.scene_config()  # the preset and params resolve (PanosuncgError naming the key)
        frames = self.trajectory_config().frames
        if frames > MAX_FRAMES:
            raise PanosuncgError(f"trajectories.params.frames: at most {MAX_FRAMES} in a build, got {frames}")
        return self

    def scene_ids(self) -> list[tuple[str, int]]:
        """``[(scene id, seed), ...]`` in build order."""
        first = self.scenes.seed
        return [(f"scene_{first + i:05d}", first + i) for i in range(self.scenes.count)]

    def splits_map(self) -> dict[str, list[str]]:
        """``{"train": [ids], "val": [...], "test": [...]}``, disjoint, in scene order."""
        ids = [sid for sid, _ in self.scene_ids()]
        a, b = self.splits.train, self.splits.train + self.splits.val
        return {"train": ids[:a], "val": ids[a:b], "test": ids[b:]}

    def scene_config(self) -> SceneConfig:
        """The validated :class:`panosuncg.scenes.SceneConfig` of this build (preset + params)."""
        try:
            base = load_preset(self.scenes.preset).model_dump(mode="json")
        except PanosuncgError as exc:
            raise PanosuncgError(f"scenes.preset: {exc}") from None
        return validate(SceneConfig, merge(base, self.scenes.params.model_dump(mode="json")), prefix="scenes.params")

    def trajectory_config(self) -> TrajectoryConfig:
        """The validated :class:`panosuncg.trajectories.config.TrajectoryConfig` (params + noise_scale)."""
        params = {**self.trajectories.params.model_dump(mode="json"), "noise_scale": self.trajectories.noise_scale}
        return validate(TrajectoryConfig, params, prefix="trajectories.params")


def config_from_dict(data: dict, source: str | os.PathLike | None = None) -> BuildConfig:
    """Validate a parsed mapping, including the scene and trajectory parameters they resolve to."""
    return validate(BuildConfig, data, source)


def load_build_config(config: str | os.PathLike) -> BuildConfig:
    """A preset name (``tiny``, ``small``, ``paper``, ``panosuncg``) or a TOML file -> BuildConfig.

    ``scenes.files`` are relative to the file that lists them.
    """
    return load(BuildConfig, config, BUILDS, relative_keys=("scenes.files",))
