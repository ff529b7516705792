"""``python -m fastrail.cli``."""

import sys

from .main import main

sys.exit(main())
