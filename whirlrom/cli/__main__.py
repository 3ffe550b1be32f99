"""``python -m whirlrom.cli``: the ``whirlrom`` command."""

import sys

from . import main

sys.exit(main())
