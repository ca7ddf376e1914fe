"""``python -m er50hmi.vcell``: see :mod:`er50hmi.vcell.cli`."""

import sys

from er50hmi.vcell.cli import main

sys.exit(main())
