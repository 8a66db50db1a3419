"""The logs in a folder: what a dropped folder, ``imuscope FOLDER`` and ``imuscope score FOLDER`` open.

A folder that is itself a multi-file export (a Sensor Logger or x-IMU3 export, an EuRoC
sequence, a ROS 2 bag: ``imuscope.core.logs.exports``) is one recording, and so is such a folder met
inside the folder given. Every file left out is named with the reason, so "3 of 4 logs" never
hides what was not read.
"""

from __future__ import annotations

import os
from pathlib import Path

from imuscope.core.errors import LogFormatError

MAX_FILES_EXAMINED = (
    2000  # a home folder given by mistake must not keep the program busy for minutes
)


def _reason(error: LogFormatError) -> str:
    """The problem of a refused file, short: "unknown log format (first line 'a,b')"."""
    problem = error.problem.split("; expected one of")[
        0
    ]  # the list of formats is in docs/formats.md
    return problem if len(problem) <= 160 else problem[:159] + "…"


def logs_in_folder(
    folder, limit: int = 500, max_files: int = MAX_FILES_EXAMINED
) -> tuple[list[str], list[str], bool]:
    """(logs, skipped, stopped_early) of :func:`scan_folder`, the skipped files by name only."""
    logs, skipped, stopped = scan_folder(folder, limit, max_files)
    return logs, [name for name, _ in skipped], stopped


def scan_folder(
    folder, limit: int = 500, max_files: int = MAX_FILES_EXAMINED, column_map=None
) -> tuple[list[str], list[tuple[str, str]], bool]:
    """(logs, skipped, stopped_early): the recordings under ``folder`` (subfolders too, in sorted
    order, hidden ones left out) — files a log reader recognises from their content
    (``imuscope.core.logs.detect_format``) and folders that are multi-file exports, each one recording —,
    the other files as (relative path, why it was skipped), and whether the walk stopped at
    ``limit`` logs or ``max_files`` files looked at. With a ``column_map`` (a ColumnMap), the files
    whose header has every column the map names are logs too."""
    from imuscope.core.logs import detect_format
    from imuscope.core.logs.exports import folder_is_export

    folder = Path(folder)
    if folder_is_export(folder):
        return [str(folder)], [], False
    logs, skipped, examined = [], [], 0
    for root, dirs, files in os.walk(folder):
        exports = [
            d for d in sorted(dirs) if not d.startswith(".") and folder_is_export(Path(root) / d)
        ]
        logs += [str(Path(root) / d) for d in exports]
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d not in exports)
        for name in sorted(f for f in files if not f.startswith(".")):
            if len(logs) >= limit or examined >= max_files:
                return sorted(logs), skipped, True
            examined += 1
            path = Path(root) / name
            try:
                detect_format(path)
            except LogFormatError as exc:
                if column_map is not None and _map_fits(path, column_map):
                    logs.append(str(path))
                    continue
                reason = _reason(exc) + (
                    "; the column map does not fit it" if column_map is not None else ""
                )
                skipped.append((str(path.relative_to(folder)), reason))
                continue
            logs.append(str(path))
    return sorted(logs), skipped, False


def _map_fits(path, column_map) -> bool:
    from imuscope.core.logs.column_map import read_header_columns

    columns = read_header_columns(path, column_map)
    return columns is not None and column_map.fits(columns)
