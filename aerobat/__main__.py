"""``python -m aerobat`` = the ``aerobat`` command."""

import sys

from aerobat.cli import main

sys.exit(main())
