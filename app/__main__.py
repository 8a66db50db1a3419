import sys

from imuscope.app.cli import main

sys.exit(main())
