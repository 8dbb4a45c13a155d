"""One configuration system: a strict base model, one loader, one error format, one composition rule.

Every settings file of the project (scene presets, dataset builds, training runs, planner
settings) is a TOML file (``.toml``; JSON ``.json`` reads the same way) validated into a
:class:`ConfigModel`, and is named by :func:`load` either as a **preset** (a name such as
``tiny``, for a file shipped in the package and read through :mod:`importlib.resources`,
see :class:`Presets`) or as a **path**.

Rules:

- *Which file.* A path object, or a string ending in ``.toml`` / ``.json``, is a path; any
  other string is a preset name, or a path if no preset has that name.
- *Composition.* A file may say ``extends = "<preset name or path>"`` at its top level (a
  path relative to the file that says it; a relative path in a packaged preset stays inside
  the packaged presets). The parent is read first (recursively), then the child is merged
  into it key by key: where the parent's and the child's values are both tables, they are
  merged by this same rule; otherwise the child's value replaces the parent's (arrays are
  replaced, not joined). ``extends`` itself is dropped. A chain that comes back to a file
  already in it is an error.
- *Types.* Data is validated strictly, as it is written: an integer field takes only an
  integer (not ``"64"``, ``64.0`` or ``true``), a boolean field only ``true``/``false``, a
  float field an integer or a float, a string field only a string. Unknown keys are errors,
  in nested tables too. Models are frozen. (Keyword construction in Python stays lax.)
- *Errors.* Every problem is one :class:`~panosuncg.errors.PanosuncgError`, one line,
  ``<file>: <dotted.key>: <problem>`` (``<file>: <problem>`` for a whole file), where
  ``<file>`` is the file of the ``extends`` chain that set the key, else the file loaded.

:func:`overrides_of` makes the model of a nested table of *overrides* of another model (for
example a build's ``[trajectories] params``, which are planner fields): each key given is
validated as that model's field, unknown keys are errors, and it dumps only the keys given.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import posixpath
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError, create_model, model_serializer

from panosuncg.errors import PanosuncgError

__all__ = ["ConfigModel", "Presets", "load", "read", "validate", "overrides_of", "options_of", "merge"]

M = TypeVar("M", bound=BaseModel)
MAX_BYTES = 1 << 20  # a settings file is a few kB; anything this big is the wrong file
SUFFIXES = (".toml", ".json")
Key = tuple[str, ...]
Source = str | os.PathLike | None


class ConfigModel(BaseModel):
    """Base of every settings model: unknown keys are errors, instances are frozen.

    Validate data with :func:`validate` (strict types, the one error format).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class Presets:
    """A family of presets shipped in the package: files ``<prefix><name>.toml`` in the
    folder ``folder`` of the ``panosuncg`` package (names may contain ``/`` for sub-folders
    when ``nested``). ``kind`` names the family in messages ("scene preset")."""

    kind: str
    folder: str
    prefix: str = ""
    nested: bool = False

    def root(self) -> Traversable:
        return resources.files("panosuncg").joinpath(*self.folder.split("/"))

    def names(self) -> list[str]:
        """Every preset name, sorted."""
        out: list[str] = []

        def walk(d: Traversable, rel: str) -> None:
            for f in d.iterdir():
                if f.is_dir() and self.nested:
                    walk(f, f"{rel}{f.name}/")
                elif f.is_file() and f.name.startswith(self.prefix) and f.name.endswith(".toml"):
                    out.append(rel + f.name.removeprefix(self.prefix).removesuffix(".toml"))

        walk(self.root(), "")
        return sorted(out)

    def file(self, name: str) -> Traversable:
        """The packaged file of preset ``name``; PanosuncgError listing the presets if unknown."""
        if name not in self.names():  # also keeps "../x" inside the folder
            raise PanosuncgError(f"unknown {self.kind} {name!r} (available: {', '.join(self.names())})")
        *dirs, last = name.split("/")
        return self.root().joinpath(*dirs, f"{self.prefix}{last}.toml")

    def relative(self, of: Traversable, path: str) -> Traversable | None:
        """The packaged file at ``path`` relative to the packaged file ``of`` (None if none)."""
        root = str(self.root())
        rel = posixpath.normpath(posixpath.join(posixpath.dirname(Path(str(of)).relative_to(root).as_posix()), path))
        if rel.startswith(".."):
            return None
        f = self.root().joinpath(*rel.split("/"))
        return f if f.is_file() else None


def merge(base: Mapping, over: Mapping) -> dict:
    """``over`` merged into ``base`` by the composition rule (tables merge, the rest replaces)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), Mapping) else v
    return out


def _leaves(data: Mapping, prefix: Key = ()) -> Iterable[Key]:
    for k, v in data.items():
        if isinstance(v, Mapping) and v:
            yield from _leaves(v, (*prefix, k))
        else:
            yield (*prefix, k)


def _is_path(config: str | os.PathLike, presets: Presets | None) -> bool:
    if not isinstance(config, str) or presets is None:
        return True
    return config.endswith(SUFFIXES) or (config not in presets.names() and Path(config).is_file())


def _parse(text: str, suffix: str, source: str) -> dict:
    try:
        data = json.loads(text) if suffix == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise PanosuncgError(f"invalid {'JSON' if suffix == '.json' else 'TOML'} ({exc})", source) from None
    if not isinstance(data, dict):
        raise PanosuncgError("must hold a table of settings", source)
    return data


def _read_file(path: Path, presets: Presets | None) -> str:
    try:
        if path.stat().st_size > MAX_BYTES:
            raise PanosuncgError(f"over {MAX_BYTES >> 20} MiB; not a settings file", path)
        return path.read_text(encoding="utf-8")
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError):
        known = f" ({presets.kind}s: {', '.join(presets.names())})" if presets else ""
        raise PanosuncgError(f"file not found{known}", path) from None
    except UnicodeDecodeError:
        raise PanosuncgError("not UTF-8 text (a binary file?)", path) from None
    except OSError as exc:
        raise PanosuncgError(f"unreadable ({exc.strerror})", path) from None


def read(config: str | os.PathLike, presets: Presets | None, relative_keys: Iterable[str] = ()
         ) -> tuple[dict, dict[Key, str], str, str]:
    """Read a preset or a file with its ``extends`` chain merged in.

    Args:
        config: a preset name or a path (see the module's rules).
        presets: the family preset names and ``extends`` names refer to (None: paths only).
        relative_keys: dotted keys whose values (a string or a list of strings) are paths
            relative to the file that sets them; they are made relative to the working
            directory (joined with the file's folder).

    Returns:
        (merged data, {key path: file that set it}, the file loaded, its stem or preset name).
    """
    if _is_path(config, presets):
        path = Path(config)
        top: Path | Traversable = path
        stem = path.stem
    else:
        top, stem = presets.file(str(config)), str(config).rsplit("/", 1)[-1]  # type: ignore[union-attr]
    origins: dict[Key, str] = {}
    data = _read_chain(top, presets, tuple(relative_keys), origins, ())
    return data, origins, str(top), stem


def _read_chain(f: Path | Traversable, presets: Presets | None, rel_keys: tuple[str, ...],
                origins: dict[Key, str], seen: tuple[str, ...]) -> dict:
    src = str(f)
    seen = (*seen, _ident(f))
    text = _read_file(f, presets) if isinstance(f, Path) else f.read_text(encoding="utf-8")
    data = _parse(text, Path(src).suffix.lower(), src)
    for key in rel_keys:
        *outer, last = key.split(".")
        table = data
        for k in outer:
            table = table.get(k) if isinstance(table, dict) else None
        if isinstance(table, dict) and last in table and isinstance(f, Path):
            v = table[last]
            join = (lambda s, base=f.parent: str(base / s) if isinstance(s, str) else s)  # noqa: E731
            table[last] = [join(s) for s in v] if isinstance(v, list) else join(v)
    parent_name = data.pop("extends", None)
    if parent_name is None:
        origins.update(dict.fromkeys(_leaves(data), src))
        return data
    parent = _resolve_extends(f, parent_name, presets, src)
    if _ident(parent) in seen:
        chain = " -> ".join(Path(s).name for s in (*seen[seen.index(_ident(parent)):], _ident(parent)))
        raise PanosuncgError(f"extends: cycle ({chain})", src)
    base = _read_chain(parent, presets, rel_keys, origins, seen)
    origins.update(dict.fromkeys(_leaves(data), src))
    return merge(base, data)


def _ident(f: Path | Traversable) -> str:
    return os.path.realpath(f) if isinstance(f, Path) else str(f)


def _resolve_extends(f: Path | Traversable, name: object, presets: Presets | None, src: str
                     ) -> Path | Traversable:
    if not isinstance(name, str) or not name:
        raise PanosuncgError(f"extends: must be a preset name or a path, got {name!r}", src)
    if isinstance(f, Path):
        rel = Path(os.path.normpath(f.parent / name))
        if presets is None or name.endswith(SUFFIXES) or (name not in presets.names() and rel.is_file()):
            if not rel.is_file():
                raise PanosuncgError(f"extends: file not found: {rel}", src)
            return rel
    assert presets is not None  # packaged files belong to a family
    if name.endswith(SUFFIXES):
        found = presets.relative(f, name)
        if found is None:
            raise PanosuncgError(f"extends: no packaged {presets.kind} file {name!r}", src)
        return found
    try:
        return presets.file(name)
    except PanosuncgError as exc:
        raise PanosuncgError(f"extends: {exc.message}", src) from None


def _json_default(v: object) -> object:
    raise TypeError(f"a TOML date/time ({v}) is not a setting value")


def _where(loc: tuple) -> str:
    out = ""
    for p in loc:
        out += f"[{p}]" if isinstance(p, int) else f".{p}" if out else str(p)
    return out


def validate(model: type[M], data: Mapping, source: Source = None, prefix: str = "",
             origins: Mapping[Key, str] | None = None) -> M:
    """``model`` validated from ``data`` with strict types; PanosuncgError
    ``<file>: <prefix.dotted.key>: <problem>`` for the first problem (and a count of the others).
    A validator may raise PanosuncgError ``<dotted.key>: <problem>`` itself (no file): it gets
    ``source`` and ``prefix``.

    ``origins`` maps key paths to the file that set them (from :func:`read`); the longest
    matching one names the file, else ``source``.
    """
    try:
        text = json.dumps(data, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise PanosuncgError(str(exc), source) from None
    try:
        return model.model_validate_json(text, strict=True)
    except ValidationError as exc:
        raise config_error(exc, source, prefix, origins) from None
    except PanosuncgError as exc:  # a validator's own "<dotted.key>: <problem>", without the file
        if exc.path is not None:
            raise
        raise PanosuncgError(".".join(p for p in (prefix, exc.message) if p), source) from None


def config_error(exc: ValidationError, source: Source = None, prefix: str = "",
                 origins: Mapping[Key, str] | None = None) -> PanosuncgError:
    """The one-line PanosuncgError of a pydantic ValidationError (see :func:`validate`)."""
    err = exc.errors()[0]
    loc = tuple(err["loc"])
    for n in range(len(loc), 0, -1):
        if origins and loc[:n] in origins:
            source = origins[loc[:n]]
            break
    key = ".".join(p for p in (prefix, _where(loc)) if p)
    if err["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
        problem = "unknown key"
    elif err["type"] in ("missing", "missing_keyword_argument"):
        problem = "required, missing"
    else:
        problem = err["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")
    more = f" (and {exc.error_count() - 1} more problems)" if exc.error_count() > 1 else ""
    return PanosuncgError(f"{key}: {problem}{more}" if key else f"{problem}{more}", source)


def load(model: type[M], config: str | os.PathLike, presets: Presets | None, *,
         relative_keys: Iterable[str] = (), prepare: Callable[[dict], dict] | None = None) -> M:
    """``model`` from a preset name or a file (see the module's rules).

    A model with a ``name`` field gets the preset name or file stem as ``name`` when the
    file loaded does not set one. ``prepare`` may edit the merged data before validation
    (overrides from the command line).
    """
    data, origins, source, stem = read(config, presets, relative_keys)
    if "name" in model.model_fields and "name" not in _own_keys(origins, source):
        data["name"] = stem
    if prepare is not None:
        data = prepare(data)
    return validate(model, data, source, origins=origins)


def _own_keys(origins: Mapping[Key, str], source: str) -> set[str]:
    return {k[0] for k, s in origins.items() if s == source}


class _Overrides(ConfigModel):
    """Overrides of another model's fields: dumps hold only the keys that were given."""

    @model_serializer(mode="wrap")
    def _given(self, handler):
        return {k: v for k, v in handler(self).items() if k in self.model_fields_set}


@functools.cache
def overrides_of(model: type[BaseModel]) -> type[ConfigModel]:
    """A model of overrides of ``model``: its fields, all optional (None: not given), each
    validated like ``model``'s field when given (nested models: overrides of them).
    Cross-field checks are left to ``model`` itself, once the overrides are applied."""
    fields: dict[str, Any] = {}
    for name, f in model.model_fields.items():
        ann, meta = f.annotation, list(f.metadata)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            ann, meta = overrides_of(ann), []
        fields[name] = ((Annotated[(ann, *meta)] if meta else ann) | None, None)
    return create_model(f"{model.__name__}Overrides", __base__=_Overrides, __doc__=f"Overrides of {model.__name__}.",
                        **fields)


def options_of(fn: Callable, exclude: Iterable[str] = ()) -> type[ConfigModel]:
    """A model of keyword options of ``fn`` (its annotated parameters with defaults, minus
    ``exclude``), all optional; dumps hold only the keys given (pass them as ``**dump``)."""
    skip = set(exclude)
    fields = {}
    for p in inspect.signature(fn).parameters.values():
        if p.default is not inspect.Parameter.empty and p.name not in skip:
            # one annotation at a time: others (the return type) may name TYPE_CHECKING imports
            ann = eval(p.annotation, fn.__globals__) if isinstance(p.annotation, str) else p.annotation
            fields[p.name] = (ann | None, None)
    return create_model("".join(w.title() for w in fn.__name__.split("_")) + "Options", __base__=_Overrides, __doc__=f"Options of {fn.__name__}.", **fields)
