"""``python -m er50hmi.vcell``: see :mod:`er50hmi.vcell.cli`."""

import sys

from er50hmi.vcell.cli import main

if __name__ == "__main__":   # importing this module (pkgutil walks) must not run the cell
    sys.exit(main())
