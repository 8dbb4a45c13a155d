"""CLI: ``panosuncg demo``, the whole tiny pipeline on the embedded default."""

from __future__ import annotations

import click


@click.command("demo")
@click.option("--out", type=click.Path(file_okay=False), default=None, help="Output folder (default: a new temporary folder).")
def command(out: str | None) -> None:
    """Build the tiny dataset, run the shipped baseline, score it, print the table."""
    click.echo("panosuncg demo will: build the 'tiny' dataset, predict with the shipped baseline, score it.")


COMMANDS = [command]
