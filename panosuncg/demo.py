"""``panosuncg demo``: the whole pipeline on the embedded ``tiny`` preset.

build (scenes -> trajectories -> Mitsuba renders) -> predict with the shipped
baseline -> score against a trivial reference -> print the paper-style table,
write a contact sheet and a short report. No arguments, no network.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from panosuncg.errors import PanosuncgError


@dataclass
class DemoResult:
    """Where the demo's outputs are, and its scores."""

    out: Path
    dataset: Path
    report: Path
    preview: Path
    table: str
    seconds: dict[str, float] = field(default_factory=dict)


def run_demo(out: str | os.PathLike | None = None, *, preset: str = "tiny", checkpoint: str | os.PathLike | None = None,
             echo=print) -> DemoResult:
    """Run the tiny end-to-end pipeline into ``out`` (default: a new temporary folder).

    Re-running on the same ``out`` resumes the build and recomputes everything after it.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from panosuncg.dataset.build import build
    from panosuncg.dataset.config import load_build_config
    from panosuncg.models.predict import predict_dataset, shipped_weights
    from panosuncg.preview import contact_sheet, first_trajectory, top_down_map
    from panosuncg.scoring import leaderboard_markdown, score
    from panosuncg.scoring.reference import write_constant_submission

    if checkpoint is None and not shipped_weights().exists():
        raise PanosuncgError(f"the shipped baseline weights are missing ({shipped_weights()}); reinstall panosuncg")
    out = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="panosuncg-demo-"))
    out.mkdir(parents=True, exist_ok=True)
    dataset = out / "dataset"
    seconds: dict[str, float] = {}

    t = time.perf_counter()
    echo(f"[1/4] building the {preset!r} dataset (procedural scenes, trajectories, Mitsuba renders) -> {dataset}")
    cfg = load_build_config(preset)
    with Progress(TextColumn("      frames"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), transient=True) as bar:
        task = bar.add_task("build", total=None)
        build(cfg, dataset, resume=dataset.exists(), workers=0,
              on_progress=lambda done, total: bar.update(task, completed=done, total=total))
    seconds["build"] = time.perf_counter() - t

    t = time.perf_counter()
    echo("[2/4] predicting depth and camera motion on the test split with the shipped baseline")
    subs = {"baseline": out / "submission", "reference": out / "submission_constant"}
    for p in subs.values():
        if p.exists():
            import shutil

            shutil.rmtree(p)
    predict_dataset(dataset, subs["baseline"], checkpoint=checkpoint, split="test", progress=False)
    write_constant_submission(dataset, subs["reference"], split="test")
    seconds["predict"] = time.perf_counter() - t

    t = time.perf_counter()
    echo("[3/4] scoring both submissions with the benchmark harness (paper's Tables 1 and 2)")
    reports = {}
    for name, sub in subs.items():
        reports[name] = score(sub, dataset, split="test")
        reports[name].write(out / f"report_{name}.json")
    table = leaderboard_markdown(list(reports.values()), metric="abs_rel")
    seconds["score"] = time.perf_counter() - t

    t = time.perf_counter()
    echo("[4/4] drawing the preview")
    scene, traj = first_trajectory(dataset, split="test")
    preview = contact_sheet(dataset, scene, traj, out / "preview.png")
    top_down_map(dataset, scene, out / "preview_map.png")
    seconds["preview"] = time.perf_counter() - t

    from panosuncg.fileio import write_text

    lines = [
        "# panosuncg demo",
        "",
        f"Dataset: `{dataset}` (preset `{preset}`), scored on its test split.",
        "",
        table,
        "Timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in seconds.items()),
        "",
        f"Full reports: `{out / 'report_baseline.md'}`, `{out / 'report_reference.md'}`; preview: `{preview}`.",
    ]
    report = out / "REPORT.md"
    write_text(report, "\n".join(lines) + "\n")
    return DemoResult(out=out, dataset=dataset, report=report, preview=preview, table=table, seconds=seconds)
