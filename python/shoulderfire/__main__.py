"""``python -m shoulderfire ...`` runs the command line."""
import sys

from .command.cli import main

sys.exit(main())
