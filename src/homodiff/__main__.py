"""``python -m homodiff``: the command line (see homodiff.cli)."""

import sys

from homodiff.cli import main

if __name__ == "__main__":
    sys.exit(main())
