"""Rank several score reports of the same dataset split by one metric."""

from __future__ import annotations

import os

from panosuncg.errors import PanosuncgError
from panosuncg.scoring.report import (
    EXTRA_COLUMNS,
    POSE_EXTRA_COLUMNS,
    TABLE1_COLUMNS,
    TABLE2_COLUMNS,
    Report,
    fmt,
    md_escape,
    metric_direction,
)
from panosuncg.scoring.submission import printable


def rank(reports: list[Report], metric: str = "abs_rel") -> list[tuple[int | None, Report]]:
    """Reports best first by ``metric`` (direction known per metric); equal values share a
    rank; reports without the metric come last with rank None.

    Raises:
        PanosuncgError when the reports were scored on different datasets or splits.
    """
    direction = metric_direction(metric)
    if not reports:
        raise PanosuncgError("no reports to rank")
    ref = reports[0].dataset
    for r in reports[1:]:
        if (r.dataset["manifest_sha256"], r.dataset["split"]) != (ref["manifest_sha256"], ref["split"]):
            raise PanosuncgError(
                f"report of {printable(r.method)!r} was scored on {r.dataset['split']} of dataset {r.dataset['manifest_sha256'][:12]}, "
                f"not {ref['split']} of {ref['manifest_sha256'][:12]}; only reports of the same ground truth can be ranked"
            )
    have = [r for r in reports if r.metric(metric) is not None]
    sign = -1.0 if direction == "higher" else 1.0
    have.sort(key=lambda r: (sign * r.metric(metric), r.method))
    out: list[tuple[int | None, Report]] = []
    for i, r in enumerate(have):
        same = out and out[-1][1].metric(metric) == r.metric(metric)
        out.append((out[-1][0] if same else i + 1, r))
    return out + [(None, r) for r in reports if r.metric(metric) is None]


def leaderboard_markdown(reports: list[Report], metric: str = "abs_rel") -> str:
    """A Markdown leaderboard: rank, method, the ranking metric, then Table 1 and Table 2 columns."""
    ranked = rank(reports, metric)
    ds = reports[0].dataset
    cols = [c for c in TABLE1_COLUMNS + TABLE2_COLUMNS if c[0] != metric]
    title = dict(TABLE1_COLUMNS + TABLE2_COLUMNS + EXTRA_COLUMNS + POSE_EXTRA_COLUMNS).get(metric, metric)
    head = ["Rank", "Method", f"**{title}** ({metric_direction(metric)} is better)", *[t for _, t in cols], "Align"]
    lines = [
        f"# Leaderboard — PanoSUNCG {ds['split']} (manifest `{ds['manifest_sha256'][:12]}`)",
        "",
        "| " + " | ".join(head) + " |",
        "|--:|:--|" + "--:|" * (len(head) - 3) + ":--|",
    ]
    for pos, r in ranked:
        m = r.metrics
        cells = ["–" if pos is None else str(pos), md_escape(r.method), fmt(metric, m.get(metric))]
        cells += [fmt(k, m.get(k)) for k, _ in cols]
        cells.append(md_escape(str(r.options.get("align", "–"))) if r.depth else "–")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def leaderboard(paths: list[str | os.PathLike], metric: str = "abs_rel") -> str:
    """Load report JSON files and return the Markdown leaderboard."""
    return leaderboard_markdown([Report.from_json(p) for p in paths], metric)
