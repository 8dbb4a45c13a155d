"""CLI: ``panosuncg check DATASET``, the validator a builder runs before publishing."""

from __future__ import annotations

import math

import click

MAX_LISTED = 50


def _fmt(x) -> str:
    if isinstance(x, float):
        return "-" if math.isnan(x) else f"{x:.3g}"
    if isinstance(x, dict):
        return ", ".join(f"{k} {_fmt(v)}" for k, v in x.items())
    if isinstance(x, list):
        return ", ".join(map(str, x))
    return str(x)


@click.command("check")
@click.argument("dataset", type=click.Path(file_okay=False))
@click.option("--samples", default=8, show_default=True, help="Frame pairs per trajectory in the geometric check (0: skip it).")
@click.option("--max-ratio", default=0.7, show_default=True, help="Fail a pair whose error ratio (ground truth / perturbed pose) exceeds this.")
@click.option("--min-consistent", default=0.5, show_default=True, help="Fail a pair with fewer depth-consistent pixels than this fraction.")
@click.option("--min-height", default=64, show_default=True, help="Skip the geometric check of trajectories with a lower equirect height.")
@click.option("--preview", type=click.Path(dir_okay=False), default=None, help="Write a PNG of the checked pairs here (keep it outside DATASET).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None, help="Write the full report as JSON here.")
@click.option("--workers", type=int, default=None, help="Threads for hashing and decoding (default: CPU count, at most 8).")
@click.option("--expect", default=None, metavar="SHA256",
              help="The published sha256 of dataset.json: fail unless the manifest is exactly that one.")
def command(dataset: str, samples: int, max_ratio: float, min_consistent: float, min_height: int, preview: str | None,
            json_path: str | None, workers: int | None, expect: str | None) -> None:
    """Validate a built dataset: files and sha256 against dataset.json, splits, poses,
    frame shapes and dtypes, and the geometric consistency of depth, poses and images.

    Prints a summary and exits 1 naming every problem found, 0 if the dataset is clean.
    """
    import re

    from rich.console import Console
    from rich.table import Table

    from panosuncg.dataset.check import check_dataset
    from panosuncg.errors import PanosuncgError
    from panosuncg.fileio import write_json

    if expect is not None and not re.fullmatch(r"[0-9a-fA-F]{64}", expect.strip()):
        raise PanosuncgError(f"--expect needs a sha256 hex digest (64 hex digits), got {expect!r}")

    report = check_dataset(dataset, samples=samples, max_ratio=max_ratio, min_consistent=min_consistent,
                           min_height=min_height, preview=preview, workers=workers, progress=True, expect=expect)
    console = Console(highlight=False)
    summary = Table(title=f"dataset {dataset}", show_header=False)
    for key, value in report.summary.items():
        if key == "class_frequency":
            value = {k: f"{v:.1%}" for k, v in list(value.items())[:12]}
        summary.add_row(key, _fmt(value))
    console.print(summary)
    trajs = report.trajectories
    shown = trajs if len(trajs) <= 20 else [t for t in trajs if t.failed]
    if shown:
        geo = Table(title="geometric check (error ratio: ground truth / perturbed pose)")
        geo.add_column("trajectory", no_wrap=True)
        for col in ("frames", "pairs", "ratio med", "ratio max", "consistent", "status"):
            geo.add_column(col)
        for t in shown:
            geo.add_row(t.key, str(t.frames), str(len(t.pairs)), _fmt(t.ratio_median), _fmt(t.ratio_max),
                        _fmt(t.consistent_min), "[red]FAIL[/red]" if t.failed else "ok" if t.pairs else "skipped")
        console.print(geo)
    for reason in sorted({t.skipped for t in trajs if t.skipped}):
        console.print(f"geometric check skipped for {sum(t.skipped == reason for t in trajs)} trajectories: {reason}")
    if json_path:
        write_json(json_path, report.to_dict())
    if report.ok:
        console.print(f"[green]ok[/green]: {dataset} passed every check")
        return
    click.echo(f"{len(report.problems)} problem(s) in {dataset}:", err=True)
    for p in report.problems[:MAX_LISTED]:
        click.echo(f"  {p}", err=True)
    if len(report.problems) > MAX_LISTED:
        more = " (see the JSON report)" if json_path else " (use --json for all)"
        click.echo(f"  ... and {len(report.problems) - MAX_LISTED} more{more}", err=True)
    click.get_current_context().exit(1)


COMMANDS = [command]
