"""``python -m muacp.cli``."""

import sys

from muacp.cli import main

sys.exit(main())
