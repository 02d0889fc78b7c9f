"""``python -m fixstiff`` runs the command line."""

from .cli import main

main()
