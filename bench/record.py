"""The one JSON record every benchmark writes: ``bench/results/<name>.<machine>.json``.

A record says what was measured, the command and its parameters, the machine (CPU model,
cores, ISA flags, library versions, load), the commit of the code that ran, the date, the
headline ``figures`` (each one number with its unit; ``bench/tables.py`` renders them into
README.md and bench/RESULTS.md) and free-form ``data`` (per-row details). ``Record`` is the
schema; ``tests/test_bench_records.py`` validates every committed record against it.

    from record import write_record      # bench/record.py (scripts run from bench/ on sys.path)
    write_record("render_apartment", what="...", parameters=vars(args), figures={"frame_s": (0.86, "s")})
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any, Literal

from machine import machine_info, machine_slug
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
SCHEMA = 1


class Machine(BaseModel):
    """What ran the benchmark. ``flags`` and ``libraries`` are empty only in records written
    before the writer recorded them (the record's ``notes`` say so)."""

    model_config = ConfigDict(extra="allow")
    cpu: str = Field(min_length=1)
    cores: int = Field(ge=1)
    simd: str | None
    flags: list[str]
    libraries: dict[str, str]
    loadavg: list[float] | None = Field(default=None, min_length=3, max_length=3)


class Figure(BaseModel):
    """One measured number and its unit (``"s"``, ``"MiB"``, ``"x"`` for a ratio, ``""``)."""

    model_config = ConfigDict(extra="forbid")
    value: float
    unit: str


class Record(BaseModel):
    """A benchmark's result as data (see the module docstring)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    schema_version: Literal[1] = Field(alias="schema")
    benchmark: str = Field(pattern=r"^[a-z0-9_]+$")
    name: str = Field(pattern=r"^[a-z0-9_]+$")
    what: str = Field(min_length=10)
    command: str = Field(min_length=1)
    parameters: dict[str, Any]
    machine: Machine
    commit: str = Field(pattern=r"^[0-9a-f]{7,40}(\+dirty)?$")
    date: str
    figures: dict[str, Figure] = Field(min_length=1)
    data: dict[str, Any] = {}
    notes: str = ""

    @field_validator("date")
    @classmethod
    def _iso_date(cls, v: str) -> str:
        _dt.datetime.fromisoformat(v)  # raises ValueError on anything but an ISO 8601 date/time
        return v


def git_commit(tree: Path = ROOT) -> str:
    """HEAD of ``tree``, with ``+dirty`` when its tracked files have local changes."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=tree).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                           text=True, cwd=tree).stdout.strip()
    return (head or "0000000") + ("+dirty" if dirty else "")


def record_path(name: str, machine: dict, out_dir: Path = RESULTS) -> Path:
    """Where the record ``name`` measured on ``machine`` lives: one file per benchmark and machine."""
    return out_dir / f"{name}.{machine_slug(machine)}.json"


def slug(text: str) -> str:
    """``text`` as a record name: lower case, runs of other characters as one ``_``."""
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")


def _default(o: Any) -> Any:
    try:
        return float(o)  # numpy scalars
    except (TypeError, ValueError):
        return o.tolist() if hasattr(o, "tolist") else str(o)  # arrays, then paths and the rest


def plain(obj: Any) -> Any:
    """``obj`` as plain JSON values (numpy scalars and arrays, paths, tuples converted)."""
    return json.loads(json.dumps(obj, default=_default))


def _figure(v: Any) -> dict:
    if isinstance(v, dict):
        return v
    value, unit = v
    return {"value": float(value), "unit": unit}


def write_record(name: str, *, what: str, parameters: dict, figures: dict[str, Any], data: dict | None = None,
                 notes: str = "", commit: str | None = None, path: str | os.PathLike | None = None,
                 machine: dict | None = None) -> Path:
    """Validate and write one record (to ``path``, default ``record_path(name, machine)``); return its path.

    ``figures`` maps a name to ``(value, unit)`` or ``{"value": ..., "unit": ...}``; ``commit``
    defaults to this checkout's (pass the measured tree's for A/B runs); ``name`` is reduced to
    ``slug(name)``. The file appears under its final name only complete (written beside it,
    then renamed); a record that fails the schema is kept as ``<path>.invalid`` and raises."""
    machine, name = plain(machine or machine_info()), slug(name)
    raw = {"schema": SCHEMA, "benchmark": slug(Path(sys.argv[0]).stem) or name, "name": name, "what": what,
           "command": " ".join(["python", *[_rel(a) for a in sys.argv]]), "parameters": plain(parameters),
           "machine": machine, "commit": commit or git_commit(),
           "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
           "figures": {k: _figure(v) for k, v in figures.items()}, "data": plain(data or {}), "notes": notes}
    out = Path(path) if path else record_path(name, machine)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        rec = Record.model_validate(raw)
    except ValidationError:  # keep the measurement (under a name no reader takes for a record), then fail
        out.with_name(out.name + ".invalid").write_text(json.dumps(raw, indent=1, default=str) + "\n", encoding="utf-8")
        raise
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(rec.model_dump(by_alias=True), indent=1) + "\n", encoding="utf-8")
    tmp.replace(out)
    print(f"wrote {out}")
    return out


def _rel(arg: str) -> str:
    """``arg`` relative to the repository when it is a path inside it (records stay machine-neutral)."""
    if "/" not in arg and not arg.endswith((".py", ".json", ".toml")):
        return arg
    try:
        return str(Path(arg).resolve().relative_to(ROOT))
    except (ValueError, OSError):
        return arg


def load_records(out_dir: Path = RESULTS) -> dict[str, Record]:
    """``{file name: Record}`` of every committed record; a malformed one is an error naming its file."""
    recs = {}
    for p in sorted(out_dir.glob("*.json")):
        try:
            recs[p.name] = Record.model_validate(json.loads(p.read_text(encoding="utf-8")))
        except (ValueError, OSError) as exc:
            raise SystemExit(f"{p}: not a valid benchmark record ({str(exc).splitlines()[0]})") from None
    return recs

