"""Dataset build configuration: a validated TOML file or a shipped preset.

Presets live in ``panosuncg/presets/build_<name>.toml`` (``tiny``, ``small``, ``paper``,
``panosuncg``). ``CONFIG`` on the command line is a preset name or a TOML path. Unknown
keys, wrong types (strictly: ``height = "64"`` or ``spp = 1e9`` is not an integer) and
values outside the ranges below raise one :class:`PanosuncgError` naming the file and
the dotted key; :func:`panosuncg.dataset.build.estimate` then checks memory and disk
before anything is written. Example::

    name = "tiny"
    [scenes]            # scene i (0-based) has seed `seed + i` and id scene_{seed+i:05d}
    preset = "tiny"     # a scene preset (scenes/*.toml); `params` overrides its fields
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
    [render]
    height = 64
    spp = 8
    [compute]
    chunk_frames = 8
"""

from __future__ import annotations

import os
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError, model_validator

from panosuncg.errors import PanosuncgError
from panosuncg.render.renderer import MODALITIES, RenderSettings

PRESETS = ("tiny", "small", "panosuncg", "paper")

# Upper limits of a build: far beyond any dataset this project makes, low enough that a
# typo (an extra digit) is refused at once rather than after hours or by the OOM killer.
MAX_HEIGHT = 8192
MAX_SPP = 65536
MAX_PATH_DEPTH = 1024
MAX_SCENES = 100_000
MAX_TRAJECTORIES = 1000
MAX_FRAMES = 100_000
MAX_NOISE_SCALE = 100.0
Int = Annotated[int, Strict()]  # TOML integers only: no "64", no 64.0, no true


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
IMPORT_KEYS = ("up", "scale", "floor_height", "light_strength", "sky", "exposure")


class ScenesSection(_Strict):
    """Which scenes: ``count`` scenes of a scene preset with seeds ``seed .. seed+count-1``,
    or, with ``files``, the user's own: mesh files, imported scene folders (``scene import``),
    or folders of either (sorted by name); ``count`` is then their number, scene i is
    ``files[i]`` and ``import_params`` are :func:`panosuncg.scenes.import_mesh` options."""

    preset: str = "studio"
    count: Annotated[Int, Field(ge=1, le=MAX_SCENES)] = 1
    seed: Annotated[Int, Field(ge=0, lt=2**31)] = 0
    params: dict = Field(default_factory=dict, description="overrides of the preset's fields, by section")
    files: tuple[str, ...] = ()
    import_params: dict = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _expand_files(cls, data):
        if not isinstance(data, dict) or not data.get("files"):
            return data
        found: list[str] = []
        for entry in data["files"]:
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
        if "count" in data and data["count"] != len(found):
            raise ValueError(f"count = {data['count']} but files name {len(found)} scenes (leave count out)")
        bad = sorted(set(data.get("import_params") or {}) - set(IMPORT_KEYS))
        if bad:
            raise ValueError(f"import_params: unknown {', '.join(bad)} (known: {', '.join(IMPORT_KEYS)})")
        return {**data, "files": found, "count": len(found)}


class SplitsSection(_Strict):
    """Scene counts per split (sum = scenes.count); assigned in scene order."""

    train: Annotated[Int, Field(ge=0)] = 1
    val: Annotated[Int, Field(ge=0)] = 0
    test: Annotated[Int, Field(ge=0)] = 0


class TrajectoriesSection(_Strict):
    """``count`` trajectories per scene; ``params`` are planner fields (TrajectoryConfig)."""

    count: Annotated[Int, Field(ge=1, le=MAX_TRAJECTORIES)] = 1
    noise_scale: Annotated[float, Strict(), Field(ge=0, le=MAX_NOISE_SCALE, allow_inf_nan=False)] = 1.0
    params: dict = Field(default_factory=dict)


_DEFAULT = RenderSettings()


class RenderSection(_Strict):
    """Passes and quality; see :class:`panosuncg.render.renderer.RenderSettings`."""

    height: Annotated[Int, Field(ge=2, le=MAX_HEIGHT, multiple_of=2)] = _DEFAULT.height
    camera: Literal["equirect", "cubemap"] = "equirect"
    spp: Annotated[Int, Field(ge=1, le=MAX_SPP)] = _DEFAULT.spp
    max_depth: Annotated[Int, Field(ge=1, le=MAX_PATH_DEPTH)] = _DEFAULT.max_depth
    rr_depth: Annotated[Int, Field(ge=1, le=MAX_PATH_DEPTH)] = _DEFAULT.rr_depth
    light_sampling: Literal["grid", "uniform"] = _DEFAULT.light_sampling  # type: ignore[assignment]
    denoise: Annotated[bool, Strict()] = True
    denoise_quality: Literal["fast", "balanced", "high"] = _DEFAULT.denoise_quality  # type: ignore[assignment]
    modalities: Annotated[tuple[Literal[MODALITIES], ...], Field(min_length=1)] = MODALITIES  # type: ignore[valid-type]
    rgb_exr: Annotated[bool, Strict()] = False

    @model_validator(mode="after")
    def _unique(self) -> RenderSection:
        if len(set(self.modalities)) != len(self.modalities):
            raise ValueError(f"modalities lists a pass twice: {list(self.modalities)}")
        return self

    def settings(self) -> RenderSettings:
        return RenderSettings(**self.model_dump())


class ComputeSection(_Strict):
    """Task granularity and retries (they do not change the output)."""

    chunk_frames: Annotated[Int, Field(ge=1, le=MAX_FRAMES)] = 16
    retries: Annotated[Int, Field(ge=0, le=100)] = 2


class BuildConfig(_Strict):
    """Everything that defines a dataset build (stored in ``dataset.json``)."""

    name: str = "custom"
    scenes: ScenesSection = ScenesSection()
    splits: SplitsSection = SplitsSection()
    trajectories: TrajectoriesSection = TrajectoriesSection()
    render: RenderSection = RenderSection()
    compute: ComputeSection = ComputeSection()

    @model_validator(mode="after")
    def _check(self) -> BuildConfig:
        s = self.splits
        if s.train + s.val + s.test != self.scenes.count:
            raise ValueError(
                f"splits train + val + test = {s.train + s.val + s.test} must equal scenes.count = {self.scenes.count}"
            )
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

    def scene_config(self):
        """The validated :class:`panosuncg.scenes.SceneConfig` of this build."""
        from panosuncg.scenes.config import config_from_dict, load_preset

        base = load_preset(self.scenes.preset).model_dump(mode="json")
        return config_from_dict(_merge(base, self.scenes.params), "scenes.params")

    def trajectory_config(self):
        """The validated :class:`panosuncg.trajectories.config.TrajectoryConfig`."""
        from panosuncg.trajectories.config import TrajectoryConfig

        params = {**self.trajectories.params, "noise_scale": self.trajectories.noise_scale}
        try:
            return TrajectoryConfig.model_validate(params)
        except ValidationError as exc:
            raise PanosuncgError(_format_error(exc, "trajectories.params")) from None


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _format_error(exc: ValidationError, prefix: str = "") -> str:
    err = exc.errors()[0]
    key = ".".join([prefix] * bool(prefix) + [str(p) for p in err["loc"]]) or "(top level)"
    msg = err["msg"].removeprefix("Value error, ")
    more = f" (and {exc.error_count() - 1} more problems)" if exc.error_count() > 1 else ""
    if err["type"] == "extra_forbidden":
        return f"unknown key '{key}'{more}"
    return f"invalid value for '{key}': {msg}{more}"


def config_from_dict(data: dict, source: str | os.PathLike | None = None) -> BuildConfig:
    """Validate a parsed mapping, including the scene and trajectory parameters."""
    try:
        cfg = BuildConfig.model_validate(data)
    except ValidationError as exc:
        raise PanosuncgError(_format_error(exc), source) from None
    try:
        cfg.scene_config()
        frames = cfg.trajectory_config().frames
    except PanosuncgError as exc:
        raise PanosuncgError(exc.message, source) from None
    if not isinstance(frames, int) or isinstance(frames, bool) or not 2 <= frames <= MAX_FRAMES:
        raise PanosuncgError(f"invalid value for 'trajectories.params.frames': must be an integer in 2..{MAX_FRAMES}, "
                             f"got {frames!r}", source)
    if isinstance(cfg.trajectories.params.get("frames"), float):
        raise PanosuncgError("invalid value for 'trajectories.params.frames': must be an integer, got a float", source)
    return cfg


def load_build_config(config: str | os.PathLike) -> BuildConfig:
    """A preset name (``tiny``, ``small``, ``panosuncg``) or a TOML file -> BuildConfig."""
    if str(config) in PRESETS:
        text = resources.files("panosuncg").joinpath(f"presets/build_{config}.toml").read_text(encoding="utf-8")
        source: str | Path = f"preset {config}"
    else:
        source = Path(config)
        try:
            if source.stat().st_size > 1 << 20:
                raise PanosuncgError("build config is over 1 MiB; not a config file", source)
            text = source.read_text(encoding="utf-8")
        except (FileNotFoundError, IsADirectoryError, NotADirectoryError):
            raise PanosuncgError(f"build config not found (presets: {', '.join(PRESETS)})", source) from None
        except UnicodeDecodeError:
            raise PanosuncgError("build config is not UTF-8 text (a binary file?)", source) from None
        except OSError as exc:
            raise PanosuncgError(f"unreadable build config ({exc.strerror})", source) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PanosuncgError(f"invalid TOML ({exc})", source) from None
    if isinstance(source, Path):
        data.setdefault("name", source.stem)
        files = data.get("scenes", {}).get("files") if isinstance(data.get("scenes"), dict) else None
        if isinstance(files, list):  # relative to the config file
            data["scenes"]["files"] = [str(source.parent / f) if isinstance(f, str) else f for f in files]
    return config_from_dict(data, source)
