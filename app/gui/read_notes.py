"""The banner's words for what reading a log found: its warnings and the column map it was read with.

No Qt: the text is tested as it is (``tests/app/gui/test_gui_import_dialog.py``).
"""

from __future__ import annotations

from pathlib import Path

MAX_SHOWN_WARNINGS = (
    4  # the banner is a strip, not a page: the rest are counted (the report lists all)
)


def read_notes(path, warnings, mapping_how: str | None = None) -> tuple[str | None, str | None]:
    """(text, banner kind) for a log at ``path`` whose read and processing gave ``warnings``
    (``reader.warnings`` start with the file's path: it is said once), read with a column map
    described by ``mapping_how`` (None: a known format). (None, None) when there is nothing to say."""
    name = Path(path).name
    prefix = f"{path}: "
    shown = [w[len(prefix) :] if w.startswith(prefix) else w for w in warnings]
    parts = []
    if mapping_how:
        parts.append(
            f"{name} was read with {mapping_how}. A column or a unit wrong? Change the mapping."
        )
    if shown:
        listed = "".join(f"\n• {warning}" for warning in shown[:MAX_SHOWN_WARNINGS])
        more = len(shown) - MAX_SHOWN_WARNINGS
        parts.append(
            f"{'Warning' if len(shown) == 1 else 'Warnings'} on {name}:{listed}"
            + (f"\n… and {more} more (File → Save report… lists them all)" if more > 0 else "")
        )
    if not parts:
        return None, None
    return "\n".join(parts), "warning" if shown else "info"
