"""Moved to ``imuscope.core.session.live_source`` (Qt-free); this name stays for imports not yet updated."""

import sys

from imuscope.core.session import live_source as _moved

sys.modules[__name__] = _moved
