"""Moved to ``imuscope.core.session.display_frame`` (Qt-free); this name stays for imports not yet updated."""

import sys

from imuscope.core.session import display_frame as _moved

sys.modules[__name__] = _moved
