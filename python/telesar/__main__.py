"""``python -m telesar`` runs the command line."""

import sys

from telesar.cli import main

sys.exit(main())
