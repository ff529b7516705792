"""``python -m fastrail``: the same as the ``fastrail`` command."""

import sys

from .cli.main import main

sys.exit(main())
