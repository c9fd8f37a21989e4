"""``python -m shadowless``: the same as ``python -m shadowless.cli``."""

import sys

from .cli import main

sys.exit(main())
