"""CLI: `panosuncg build` (filled in by its stage)."""

from __future__ import annotations

import click

from panosuncg.errors import PanosuncgError


@click.command("build", context_settings={"ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def command(args: tuple[str, ...]) -> None:
    """Not implemented yet."""
    raise PanosuncgError("'panosuncg build' is not implemented yet")


COMMANDS = [command]
