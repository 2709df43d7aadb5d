"""`python -m gsph_cli`: the gsph command, for an interpreter whose scripts are not on PATH."""

import sys

from gsph_cli.cli import main

sys.exit(main())
