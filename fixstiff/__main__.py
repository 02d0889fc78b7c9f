"""``python -m fixstiff`` runs the command line."""

from fixstiff.cli import main

main()
