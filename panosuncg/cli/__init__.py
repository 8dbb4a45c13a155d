"""The ``panosuncg`` command: a thin layer over the Python API (SPEC section 8).

Each command group lives in its own module here and imports its heavy dependencies
inside the command, so ``--help`` stays fast. Errors are one line, not a traceback
(set ``PANOSUNCG_DEBUG=1`` to see the traceback), with a non-zero exit.
"""

from __future__ import annotations

import os
import sys

import click

from panosuncg import __version__
from panosuncg.errors import PanosuncgError

__all__ = ["cli", "main"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="panosuncg")
def cli() -> None:
    """Procedural PanoSUNCG: scenes, trajectories, Mitsuba renders, baseline, benchmark."""


def _register() -> None:
    from panosuncg.cli import build, check, demo, preview, render, scene, score, train, trajectory

    for mod in (demo, scene, trajectory, render, build, train, score, check, preview):
        for command in mod.COMMANDS:
            cli.add_command(command)


_register()


def main(argv: list[str] | None = None) -> None:
    """Console entry point."""
    debug = bool(os.environ.get("PANOSUNCG_DEBUG"))
    try:
        rv = cli.main(args=argv, prog_name="panosuncg", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except PanosuncgError as exc:
        if debug:
            raise
        click.echo(f"error: {exc}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        sys.exit(130)
    sys.exit(rv if isinstance(rv, int) else 0)
