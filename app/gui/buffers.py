"""Moved to ``imuscope.core.session.buffers`` (Qt-free); this name stays for imports not yet updated."""

import sys

from imuscope.core.session import buffers as _moved

sys.modules[__name__] = _moved
