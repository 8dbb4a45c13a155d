"""CLI: ``panosuncg build CONFIG --out DATASET [--resume] [--workers N | --scheduler ADDRESS]``."""

from __future__ import annotations

import click


@click.command("build")
@click.argument("config")
@click.option("--out", required=True, type=click.Path(file_okay=False), help="Dataset folder (SPEC section 5 layout).")
@click.option("--resume", is_flag=True, help="Finish an interrupted build (keeps finished files; same manifest).")
@click.option("--workers", type=click.IntRange(0), default=None,
              help="Local Dask worker processes (default: one per core up to 128-row frames, else one per 2 cores; 0 = no Dask, run here).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on an existing Dask cluster, e.g. tcp://host:8786 (workers must see --out).")
@click.option("--threads", type=click.IntRange(1), default=None, help="Dr.Jit threads per worker (default: cores / workers).")
@click.option("--memory-limit", default=None, metavar="SIZE",
              help="Memory limit per local worker, e.g. 4GiB (default: the machine's memory / workers); "
                   "a worker past it is restarted and its task retried.")
def command(config: str, out: str, resume: bool, workers: int | None, scheduler: str | None, threads: int | None,
            memory_limit: str | None) -> None:
    """Build a dataset from CONFIG: a preset name (tiny, small, paper, panosuncg) or a TOML file."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from panosuncg.dataset.build import build
    from panosuncg.dataset.config import load_build_config
    from panosuncg.errors import PanosuncgError

    if workers is not None and scheduler is not None:
        raise PanosuncgError("use either --workers or --scheduler, not both")
    cfg = load_build_config(config)
    columns = (TextColumn("frames"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
               TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    bar = Progress(*columns)
    task = bar.add_task("build", total=None, rate="")

    def progress(done: int, expected: int) -> None:
        if not bar.live.is_started:  # start drawing once the output folder was accepted
            bar.start()
        t = bar.tasks[0]
        rate = f"{done / t.elapsed:.2f} frames/s" if t.elapsed and done else ""
        bar.update(task, completed=done, total=expected, rate=rate)

    try:
        report = build(cfg, out, resume=resume, workers=workers, scheduler=scheduler, threads=threads,
                       on_progress=progress, memory_limit=memory_limit)
    finally:
        if bar.live.is_started:
            bar.stop()
    peak = max(report.peak_rss_mib.values(), default=0.0)
    limit = f" of a {report.memory_limit_mib:.0f} MiB limit" if report.memory_limit_mib else ""
    click.echo(f"built {cfg.name!r}: {report.frames} frames in {report.seconds:.1f} s "
               f"(peak worker memory {peak:.0f} MiB{limit}) -> {report.out}")


COMMANDS = [command]
