"""Entry point of the PyInstaller build: the same `imuscope` command line."""

import sys

from imuscope.app.cli import main

sys.exit(main())
