"""Moved to ``imuscope.core.session.backend`` (Qt-free); this name stays for imports not yet updated."""

import sys

from imuscope.core.session import backend as _moved

sys.modules[__name__] = _moved
