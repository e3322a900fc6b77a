"""``python -m powerfit`` runs the CLI (signal handlers first: :mod:`powerfit._entry`)."""

from powerfit._entry import main

main()
