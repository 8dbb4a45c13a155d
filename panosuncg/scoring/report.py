"""The score report: versioned JSON, Markdown tables in the paper's layout, CSV.

JSON schema 1::

    {"schema": 1, "harness": {"name": "panosuncg.bench", "version": ...},
     "method": str, "meta": {...meta.json...},
     "submission": {"path", "format": "dir"|"zip", "depth": bool, "poses": bool, "ignored_files": [...]},
     "dataset": {"root", "split", "manifest_sha256", "trajectories", "frames"},
     "options": {"align", "min_depth", "max_depth", "seam_cols", "pose_scale"},
     "depth": null | {"frames", "frames_scored", "frames_without_valid_gt",
                      "metrics": {name: value}, "scale_ratio": null | {"min", "median", "max", "std"},
                      "per_scene": {scene: {"frames", "metrics"}}, "per_trajectory": {key: {...}}},
     "pose": null | {"pairs", "metrics": {"rpe_t", "rpe_t_rmse", "rpe_t_median", "rpe_r", ...,
                     "ate", "ate_mean", "ate_median"},
                     "per_trajectory": {key: {"pairs", "scale", "metrics"}}}}

Depth metric names are :data:`panosuncg.scoring.metrics.NAMES`; ``rpe_t``/``rpe_r`` are
means over all consecutive pairs (metres / degrees), ``ate`` the RMSE (metres).
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

from panosuncg import __version__
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import json_text, read_json, write_text
from panosuncg.scoring.metrics import NAMES, higher_is_better

SCHEMA = 1
POSE_NAMES = ("rpe_t", "rpe_t_rmse", "rpe_t_median", "rpe_r", "rpe_r_rmse", "rpe_r_median", "ate", "ate_mean", "ate_median")
"""Pose metric names: RPE means over pairs (m, deg), their RMSE and median; ``ate`` is the ATE RMSE (m)."""

TABLE1_COLUMNS = (
    ("abs_rel", "AbsRel"), ("sq_rel", "SqRel"), ("rmse", "RMSE"), ("rmse_log", "RMSElog"),
    ("delta1", "δ<1.25"), ("delta2", "δ<1.25²"), ("delta3", "δ<1.25³"),
)
TABLE2_COLUMNS = (("rpe_r", "RPE-R (deg)"), ("rpe_t", "RPE-T (m)"))
EXTRA_COLUMNS = (
    ("log10", "log10"), ("silog", "SILog"), ("delta_1.05", "δ<1.05"), ("delta_1.10", "δ<1.10"),
    ("seam_abs_rel", "Seam AbsRel"), ("abs_rel_wcos", "AbsRel (cos)"), ("rmse_wcos", "RMSE (cos)"),
    ("delta1_wcos", "δ<1.25 (cos)"),
)
POSE_EXTRA_COLUMNS = (
    ("rpe_r_rmse", "RPE-R RMSE"), ("rpe_r_median", "RPE-R median"), ("rpe_t_rmse", "RPE-T RMSE"),
    ("rpe_t_median", "RPE-T median"), ("ate", "ATE RMSE (m)"),
)


_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|#!~&$])")  # what starts emphasis, code, links, HTML, cells, math


def md_escape(text: str) -> str:
    """``text`` as literal Markdown inline text: control characters (newlines) shown as
    escapes, and the characters that open emphasis, code, links, HTML, entities, table
    cells or math backslash-escaped (CommonMark), so a method name cannot add headings,
    rows, links or HTML. Meant for text inside a table cell or after ``## ``."""
    from panosuncg.scoring.submission import printable

    return _MD_SPECIAL.sub(r"\\\1", printable(text))


def _finite(x):
    """A copy of a JSON-ready value with non-finite floats as None (strict JSON has no NaN)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x


def metric_direction(name: str) -> str:
    """``"higher"`` or ``"lower"`` is better; raises PanosuncgError for an unknown metric."""
    if name not in NAMES and name not in POSE_NAMES:
        raise PanosuncgError(f"unknown metric {name!r} (known: {', '.join(NAMES + POSE_NAMES)})")
    return "higher" if higher_is_better(name) else "lower"


def fmt(name: str, value: float | None) -> str:
    if value is None:
        return "–"
    return f"{value:.2f}" if name.startswith(("rpe_r", "silog")) else f"{value:.3f}"


def md_table(columns: tuple[tuple[str, str], ...], rows: list[tuple[str, dict]], first: str = "Method") -> str:
    """Markdown table: one row per ``(label, metrics)``, one column per ``(key, title)``."""
    lines = [
        "| " + " | ".join([first] + [t for _, t in columns]) + " |",
        "|:--" + "|--:" * len(columns) + "|",
    ]
    for label, m in rows:
        lines.append("| " + " | ".join([md_escape(label)] + [fmt(k, m.get(k)) for k, _ in columns]) + " |")
    return "\n".join(lines)


@dataclass
class Report:
    """Scores of one submission on one dataset split (see the module docstring for the schema)."""

    method: str
    meta: dict
    submission: dict
    dataset: dict
    options: dict
    depth: dict | None = None
    pose: dict | None = None
    schema: int = SCHEMA
    # The harness's id in reports, kept from its old package name so reports stay comparable.
    harness: dict = field(default_factory=lambda: {"name": "panosuncg.bench", "version": __version__})

    # ------------------------------------------------------------ access

    @property
    def metrics(self) -> dict[str, float | None]:
        """All headline metrics, depth and pose, in one flat dict."""
        return {**(self.depth or {}).get("metrics", {}), **(self.pose or {}).get("metrics", {})}

    def metric(self, name: str) -> float | None:
        """Value of metric ``name``, or None when this report has no such result."""
        metric_direction(name)
        return self.metrics.get(name)

    # ------------------------------------------------------------ JSON

    def to_dict(self) -> dict:
        """JSON-ready dict; a non-finite value (none is expected) is written as null."""
        d = _finite(asdict(self))
        return {"schema": d.pop("schema"), "harness": d.pop("harness"), **d}

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """The report as strict JSON text; also written atomically to ``path`` if given."""
        text = json_text(self.to_dict())
        if path is not None:
            write_text(path, text)
        return text

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> Report:
        """Load a report written by :meth:`to_json`; raises PanosuncgError naming the file."""
        d = read_json(path)
        if not isinstance(d, dict) or d.get("schema") != SCHEMA:
            raise PanosuncgError(f"not a schema-{SCHEMA} score report", path)
        try:
            return cls(**{k: d[k] for k in ("method", "meta", "submission", "dataset", "options", "depth", "pose", "schema", "harness")})
        except (KeyError, TypeError) as exc:
            raise PanosuncgError(f"malformed score report ({exc})", path) from None

    # ------------------------------------------------------------ Markdown

    def to_markdown(self, *, breakdown: bool = True) -> str:
        """Table 1 (depth) and Table 2 (pose) in the paper's layout, extras, per-scene rows."""
        ds, op = self.dataset, self.options
        out = [
            f"## {md_escape(self.method)} — PanoSUNCG {ds['split']}",
            "",
            f"Dataset manifest sha256 `{ds['manifest_sha256']}`, {ds['trajectories']} trajectories, "
            f"{ds['frames']} frames; panosuncg {self.harness['version']}; depth scale {self.meta.get('depth_scale')}.",
        ]
        if self.depth:
            d = self.depth
            out += [
                "",
                f"Depth: {d['frames_scored']} of {d['frames']} frames scored, align={op['align']}, "
                f"valid {op['min_depth']:g} < gt <= {op['max_depth']:g} m.",
                "",
                md_table(TABLE1_COLUMNS, [(self.method, d["metrics"])]),
                "",
                md_table(EXTRA_COLUMNS, [(self.method, d["metrics"])]),
            ]
            if d.get("scale_ratio"):
                r = d["scale_ratio"]
                out += ["", f"Median-scaling ratio median(gt)/median(pred) per image: min {r['min']:.4g}, "
                        f"median {r['median']:.4g}, max {r['max']:.4g}, std {r['std']:.4g}."]
            if breakdown:
                out += ["", md_table(TABLE1_COLUMNS, [(s, v["metrics"]) for s, v in d["per_scene"].items()], "Scene")]
        if self.pose:
            p = self.pose
            out += [
                "",
                f"Pose: {p['pairs']} consecutive pairs, translation scale {op['pose_scale']}.",
                "",
                md_table(TABLE2_COLUMNS, [(self.method, p["metrics"])]),
                "",
                md_table(POSE_EXTRA_COLUMNS, [(self.method, p["metrics"])]),
            ]
        return "\n".join(out) + "\n"

    # ------------------------------------------------------------ CSV

    def csv_rows(self) -> list[dict]:
        """One row per scope: ``all``, each scene, each trajectory; depth and pose columns."""
        rows: dict[tuple[str, str], dict] = {("all", "all"): {}}
        if self.depth:
            rows[("all", "all")].update(frames=self.depth["frames_scored"], **self.depth["metrics"])
            for scope in ("scene", "trajectory"):
                for k, v in self.depth[f"per_{scope}"].items():
                    rows.setdefault((scope, k), {}).update(frames=v["frames"], **v["metrics"])
        if self.pose:
            rows[("all", "all")].update(pairs=self.pose["pairs"], **self.pose["metrics"])
            for k, v in self.pose["per_trajectory"].items():
                rows.setdefault(("trajectory", k), {}).update(pairs=v["pairs"], pose_scale_factor=v["scale"], **v["metrics"])
        return [{"method": self.method, "scope": s, "id": i, **v} for (s, i), v in rows.items()]

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """CSV text of :meth:`csv_rows` (empty cells where a scope has no value)."""
        cols = ["method", "scope", "id", "frames", *NAMES, "pairs", "pose_scale_factor", *POSE_NAMES]
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for r in self.csv_rows():
            w.writerow({k: ("" if r.get(k) is None else r[k]) for k in cols})
        text = buf.getvalue()
        if path is not None:
            write_text(path, text)
        return text

    def write(self, path: str | os.PathLike, md: str | os.PathLike | None = None, csv_path: str | os.PathLike | None = None) -> None:
        """Write JSON to ``path`` and the Markdown/CSV beside it (``REPORT.md``, ``REPORT.csv``)."""
        path = Path(path)
        self.to_json(path)
        write_text(md or path.with_suffix(".md"), self.to_markdown())
        self.to_csv(csv_path or path.with_suffix(".csv"))
