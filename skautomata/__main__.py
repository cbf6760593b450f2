"""``python -m skautomata``: the console script (:mod:`skautomata.cli`)."""

import sys

from .cli import main

sys.exit(main())
