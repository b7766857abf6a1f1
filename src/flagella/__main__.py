"""``python -m flagella`` runs the command line."""

from flagella.cli.main import console

console()
