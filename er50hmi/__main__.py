import sys

from er50hmi.cli import main

sys.exit(main())
