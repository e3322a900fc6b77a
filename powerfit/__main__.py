"""``python -m powerfit`` runs the CLI."""

from powerfit.cli import main

main()
