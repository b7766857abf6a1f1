"""``python -m flagella`` runs the command line."""

import sys

from flagella.cli.main import main

sys.exit(main())
