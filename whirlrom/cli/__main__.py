"""``python -m whirlrom.cli``: the ``whirlrom`` command."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
