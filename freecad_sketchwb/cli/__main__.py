"""``python -m freecad_sketchwb.cli``: the same as the ``sketchwb`` command."""

import sys

from .main import main

if __name__ == "__main__":
    sys.exit(main())
