"""The column mappings the window remembers, one per header line, in the settings folder.

The import dialog (``imuscope.app.gui.import_dialog``) makes a column map (the JSON
``imuscope.core.logs.column_map`` validates, the one ``imuscope process FILE --map MAP.json`` takes) for
a CSV no reader recognises; it is kept here under the file's header line, so a later file with
the same header loads with it directly. The store is ``column-maps.json`` in
:func:`imuscope.core.config.config_dir`:

.. code-block:: json

    {"format": "imuscope-saved-column-maps", "version": 1,
     "maps": [{"header": "stamp;GX;GY;GZ;…", "map": {"format": "imuscope-column-map", …}}]}

An entry whose map no longer validates (a newer version's, a hand edit) is ignored, never an
error; a store that is not JSON is set aside as ``column-maps.json.bad``. A file without a
header line (``header_rows`` 0) has nothing to be known by: its mapping is not remembered.
No Qt here.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

from imuscope.core.config import config_dir
from imuscope.core.errors import LogFormatError

STORE_FILE = "column-maps.json"
STORE_FORMAT = "imuscope-saved-column-maps"
MAX_SAVED_MAPS = 200  # the newest kept: a store read at every drop of an unknown CSV stays small
HEAD_BYTES = 65536


@dataclass
class SavedMap:
    """A remembered mapping: the header line it is for and the map (a column-map JSON object)."""

    header: str
    record: dict


def store_path() -> Path:
    return config_dir() / STORE_FILE


def file_head_text(path, size: int = HEAD_BYTES) -> str:
    """The first ``size`` bytes of the (gzip-decompressed) file as text; LogFormatError if unreadable."""
    from imuscope.core.logs.textio import read_head

    return read_head(path, size).decode("utf-8", errors="replace").lstrip("\ufeff")


def load_saved_maps(path: Path | None = None) -> list[SavedMap]:
    """The remembered mappings, newest first (an unreadable store: none, set aside)."""
    from imuscope.core.files.jsonio import loads_strict
    from imuscope.core.logs.column_map import parse_column_map

    path = path or store_path()
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    except OSError:
        return []
    try:
        record = loads_strict(text)
    except LogFormatError:
        try:
            os.replace(path, path.with_name(path.name + ".bad"))
        except OSError:
            pass
        return []
    if (
        not isinstance(record, dict)
        or record.get("format") != STORE_FORMAT
        or not isinstance(record.get("maps"), list)
    ):
        return []
    saved = []
    for entry in record["maps"]:
        if not (
            isinstance(entry, dict)
            and isinstance(entry.get("header"), str)
            and isinstance(entry.get("map"), dict)
        ):
            continue
        try:
            parse_column_map(entry["map"], path)
        except LogFormatError:
            continue
        saved.append(SavedMap(entry["header"], entry["map"]))
    return saved


def header_of(text: str, record: dict) -> str | None:
    """The header line of a file's ``text`` as the map ``record`` reads it (None: no header)."""
    from imuscope.core.logs.column_map import header_line, parse_column_map

    return header_line(text, parse_column_map(record, "the mapping"))


def saved_map_for(
    log_path, store: Path | None = None, saved: list | None = None
) -> SavedMap | None:
    """The remembered mapping whose header line is the file's (None when there is none, or the
    file cannot be read: its reader reports that). ``saved``: the store already loaded."""
    saved = load_saved_maps(store) if saved is None else saved
    if not saved:
        return None
    try:
        text = file_head_text(log_path)
    except LogFormatError:
        return None
    for entry in saved:
        if header_of(text, entry.record) == entry.header:
            return entry
    return None


def remember_map(header: str | None, record: dict, store: Path | None = None) -> Path | None:
    """Keep ``record`` for files whose header line is ``header`` (replacing an older one for it);
    the store's path, or None when there is no header to know the file by."""
    from imuscope.core.files.outputs import replace_when_complete

    if not header:
        return None
    store = store or store_path()
    kept = [entry for entry in load_saved_maps(store) if entry.header != header]
    entries = [SavedMap(header, record), *kept][:MAX_SAVED_MAPS]
    text = json.dumps(
        {
            "format": STORE_FORMAT,
            "version": 1,
            "maps": [{"header": e.header, "map": e.record} for e in entries],
        },
        indent=1,
        ensure_ascii=False,
    )
    replace_when_complete(store, lambda partial: partial.write_text(text + "\n", encoding="utf-8"))
    return store


def map_text(record: dict) -> str:
    """A column map as the MAP.json file ``imuscope … --map`` reads (indented, one key a line)."""
    return json.dumps(record, indent=2, ensure_ascii=False) + "\n"
