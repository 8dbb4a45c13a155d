"""CLI: `panosuncg scene` (filled in by its stage)."""

from __future__ import annotations

import click

from panosuncg.errors import PanosuncgError


@click.command("scene", context_settings={"ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def command(args: tuple[str, ...]) -> None:
    """Not implemented yet."""
    raise PanosuncgError("'panosuncg scene' is not implemented yet")


COMMANDS = [command]
