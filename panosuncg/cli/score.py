"""CLI: ``panosuncg score`` and ``panosuncg leaderboard`` (SPEC sections 6 and 8)."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("score")
@click.argument("submission", type=click.Path(path_type=Path))
@click.option("--gt", "gt", required=True, type=click.Path(path_type=Path), help="Ground-truth dataset directory (SPEC section 5).")
@click.option("--split", default="test", show_default=True, help="Split the submission covers.")
@click.option("--align", type=click.Choice(["auto", "median", "none"]), default="auto", show_default=True,
              help="Depth alignment; auto = median for depth_scale 'relative', none for 'metric'.")
@click.option("--min-depth", type=float, default=1e-3, show_default=True, help="Valid ground truth is > this (m).")
@click.option("--max-depth", type=float, default=10.0, show_default=True, help="Valid ground truth is <= this (m).")
@click.option("--seam-cols", type=int, default=8, show_default=True, help="Columns per side for the seam error.")
@click.option("--workers", type=int, default=None, help="Reader threads (default: number of CPUs).")
@click.option("--out", "out", required=True, type=click.Path(path_type=Path), help="Report JSON to write.")
@click.option("--md", type=click.Path(path_type=Path), default=None, help="Markdown report (default: OUT with .md).")
@click.option("--csv", "csv_path", type=click.Path(path_type=Path), default=None, help="CSV report (default: OUT with .csv).")
@click.option("--html", "html_path", type=click.Path(path_type=Path), default=None,
              help="Also write a one-file HTML page safe to publish: the tables plus the submission's own predictions.")
@click.option("--html-private", "html_private", is_flag=True,
              help="PRIVATE USE ONLY: put the worst frames' ground-truth and error images on the --html page. "
                   "They give the test set away; never publish that page.")
def score(submission, gt, split, align, min_depth, max_depth, seam_cols, workers, out, md, csv_path, html_path,
          html_private) -> None:
    """Validate SUBMISSION (directory or .zip) and score it against the dataset at --gt."""
    from panosuncg.errors import PanosuncgError
    from panosuncg.scoring import score as run_score

    if html_private and html_path is None:
        raise PanosuncgError("--html-private needs --html PATH")
    report = run_score(submission, gt, split, align=align, min_depth=min_depth, max_depth=max_depth,
                       seam_cols=seam_cols, workers=workers, progress=True)
    report.write(out, md, csv_path)
    click.echo(report.to_markdown(breakdown=False))
    click.echo(f"wrote {out}, {md or out.with_suffix('.md')}, {csv_path or out.with_suffix('.csv')}", err=True)
    if html_path is not None:
        from panosuncg.scoring.html import write_html

        write_html(report, html_path, submission, gt, private=html_private)
        click.echo(f"wrote {html_path}" + (" (PRIVATE: it shows test ground truth; do not publish it)" if html_private else ""), err=True)


@click.command("leaderboard")
@click.argument("reports", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--metric", default="abs_rel", show_default=True, help="Metric to rank by (direction is known per metric).")
@click.option("--out", "out", required=True, type=click.Path(path_type=Path), help="Markdown file to write.")
def leaderboard(reports, metric, out) -> None:
    """Rank several score REPORT.json files of the same dataset split by one metric."""
    from panosuncg.fileio import write_text
    from panosuncg.scoring import leaderboard as make

    text = make(list(reports), metric)
    write_text(out, text)
    click.echo(text)


COMMANDS = [score, leaderboard]
