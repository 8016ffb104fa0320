"""``python -m isolator_opt``: the same as the ``isolator-opt`` command."""

import sys

from .cli import main

sys.exit(main())
