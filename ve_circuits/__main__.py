"""``python -m ve_circuits`` runs the command line."""

import sys

from ve_circuits.cli.app import main

sys.exit(main())
