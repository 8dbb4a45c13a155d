"""CLI: ``panosuncg demo``, the whole tiny pipeline on the embedded default."""

from __future__ import annotations

import click


@click.command("demo")
@click.option("--out", type=click.Path(file_okay=False), default=None, help="Output folder (default: a new temporary folder).")
@click.option("--checkpoint", type=click.Path(exists=True), default=None, help="Use these weights instead of the shipped baseline.")
def command(out: str | None, checkpoint: str | None) -> None:
    """Build the tiny dataset, run the shipped baseline on its test split, score it against a
    trivial reference, print the paper-style table, and write a preview and a short report."""
    from panosuncg.demo import run_demo

    result = run_demo(out, checkpoint=checkpoint, echo=click.echo)
    click.echo("")
    click.echo(result.table)
    click.echo(f"outputs in {result.out}:")
    click.echo(f"  dataset   {result.dataset}")
    click.echo(f"  report    {result.report}")
    click.echo(f"  preview   {result.preview}")
    click.echo("  timings   " + ", ".join(f"{k} {v:.1f} s" for k, v in result.seconds.items()))


COMMANDS = [command]
