"""Moved to ``imuscope.core.session.range_stats`` (Qt-free); this name stays for imports not yet updated."""

import sys

from imuscope.core.session import range_stats as _moved

sys.modules[__name__] = _moved
