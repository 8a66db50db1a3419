"""Files that appear only when complete: written beside their name, then moved onto it.

A failed or cancelled write (a full disk, an error half-way, Ctrl+C) leaves the previous file, or
none, never a truncated one that would read as a short log or a half page. What every export
of the app and the command line uses.
"""

from __future__ import annotations

import os
from pathlib import Path


def partial_path(path: Path) -> Path:
    """``.partial-NAME`` beside ``path`` (the ending kept: a ``.csv.gz`` is compressed there too)."""
    return path.with_name(f".partial-{path.name}")


def replace_when_complete(path, write, before_replace=None):
    """``write(partial_path)`` and, once it has returned (and ``before_replace()`` has, e.g. a
    check for cancellation), move the partial file onto ``path``; its result. OSError names
    ``path``, the file asked for. The partial file never stays behind."""
    path = Path(path)
    partial = partial_path(path)
    try:
        result = write(partial)
        if before_replace is not None:
            before_replace()
        os.replace(partial, path)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    finally:
        try:
            partial.unlink(missing_ok=True)
        except OSError:  # e.g. the folder is a file: nothing was written, keep the first error
            pass
    return result
