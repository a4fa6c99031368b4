"""``python -m tosd_track``: the ``tosd-track`` command."""

import sys

from .commands.cli import main

if __name__ == "__main__":
    sys.exit(main())
