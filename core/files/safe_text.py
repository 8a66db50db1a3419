"""Text from files and the network made safe to show and to hand to a spreadsheet.

- :func:`printable`: no control characters or terminal escape sequences, so a log header, a
  marker's note or a file name cannot move the cursor, retitle the window, hide text or make a
  link when printed (``imuscope.app.cli`` passes everything a command prints through it).
- :func:`csv_text_cell`: a text cell a spreadsheet will not run as a formula (a cell starting
  with ``=``, ``+``, ``-`` or ``@`` gets a leading ``'``, OWASP's advice). Only for text: numbers
  are written as numbers by their writers, negative ones included.
"""

from __future__ import annotations

import re

# ESC sequences first, whole (CSI ``ESC [ … final``, OSC/DCS/PM/APC strings up to their
# terminator, two-character escapes), so nothing of them is left to read as text; then every other
# C0 and C1 control but newline and tab, and the Unicode controls that reorder or hide text
# (bidirectional overrides and isolates, as in "Trojan Source").
_ESCAPES = re.compile(
    r"""
      \x1b\[[0-?]*[ -/]*[@-~]?                     # CSI
    | \x1b[\]PX^_].*?(?:\x07|\x1b\\|$)            # OSC, DCS, SOS, PM, APC strings
    | \x9b[0-?]*[ -/]*[@-~]?                       # CSI as one C1 character
    | [\x9d\x90\x98\x9e\x9f].*?(?:\x07|\x9c|\x1b\\|$)  # the same strings opened by C1 characters
    | \x1b[ -~]?                                   # any other escape
    """,
    re.VERBOSE | re.DOTALL,
)
_CONTROLS = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def printable(text: str) -> str:
    """``text`` without terminal escape sequences and control characters (newline and tab kept)."""
    if text.isprintable():  # the common case, and fast
        return text
    return _CONTROLS.sub("", _ESCAPES.sub("", text))


def csv_text_cell(text: str) -> str:
    """A text cell that a spreadsheet shows as text: ``'`` before a leading ``= + - @`` (or tab, CR)."""
    return "'" + text if text.startswith(_FORMULA_START) else text
