"""Moved to ``imuscope.core.session.plot_table`` (Qt-free); this name stays for imports not yet updated."""

import sys

from imuscope.core.session import plot_table as _moved

sys.modules[__name__] = _moved
