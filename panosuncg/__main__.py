"""``python -m panosuncg`` runs the CLI."""

from panosuncg.cli import main

main()
