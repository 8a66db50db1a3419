"""Files that appear only when complete, and outputs that never destroy an input or a system file.

A failed or cancelled write (a full disk, an error half-way, Ctrl+C) leaves the previous file, or
none, never a truncated one that would read as a short log or a half page: the file is written
beside its name, then moved onto it. What every export of the app and the command line uses.

Moving a file onto a name replaces whatever the name held, so what sits there is looked at
first (:func:`output_target`):

- nothing, or a regular file: written beside, then moved onto it;
- a character device or a FIFO (``/dev/null``, ``/dev/stdout``, a pipe to another program):
  written into directly; the node stays what it was, even for root;
- a folder, a block device or a socket: refused (OSError naming it), nothing written.

And an output that *is* one of the command's inputs (the same device and inode: hard links,
symbolic links and other spellings of the name included) is refused before anything runs
(:func:`refuse_inputs_as_outputs`): ``process in.csv --out in.csv`` must not replace the log.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from imuscope.core.errors import ImuscopeError

REPLACE, STREAM = "replace", "stream"


class OutputIsInput(ImuscopeError):
    """An output names a file the command reads: writing it would destroy the input."""


def partial_path(path: Path) -> Path:
    """``.partial-NAME`` beside ``path`` (the ending kept: a ``.csv.gz`` is compressed there too)."""
    return path.with_name(f".partial-{path.name}")


def output_target(path) -> str:
    """How an output goes to ``path``: REPLACE (nothing there, or a regular file: written beside,
    then moved onto it) or STREAM (a character device or a FIFO: written into, never replaced).
    A folder, a block device or a socket: OSError naming ``path``."""
    try:
        mode = os.stat(path).st_mode
    except (
        OSError,
        ValueError,
    ):  # nothing there (or no folder to hold it): the write says what is wrong
        return REPLACE
    if stat.S_ISREG(mode):
        return REPLACE
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return STREAM
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder: name a file to write", str(path))
    kind = (
        "a block device"
        if stat.S_ISBLK(mode)
        else "a socket"
        if stat.S_ISSOCK(mode)
        else "not a regular file"
    )
    raise OSError(
        errno.EINVAL,
        f"is {kind}: imuscope writes regular files, character devices and FIFOs only",
        str(path),
    )


def replace_when_complete(path, write, before_replace=None, inputs=()):
    """``write(partial_path)`` and, once it has returned (and ``before_replace()`` has, e.g. a
    check for cancellation), move the partial file onto ``path``; its result. A device or a FIFO
    at ``path`` is written into directly (``write(path)``). OSError names ``path``, the file
    asked for. The partial file never stays behind. ``inputs``: files the job read (the log an
    export comes from); ``path`` being one of them is OutputIsInput, before anything is written."""
    path = Path(path)
    refuse_inputs_as_outputs([("the file to write", path)], inputs)
    if output_target(path) == STREAM:
        try:
            return write(path)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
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


def file_identity(path) -> tuple[int, int] | None:
    """(st_dev, st_ino) of what ``path`` names (links followed), None when nothing is there."""
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return None
    return info.st_dev, info.st_ino


def _folders_holding(path):
    """The identities of every folder above ``path`` (links resolved)."""
    try:
        real = Path(os.path.realpath(path))
    except (OSError, ValueError):
        return set()
    return {identity for parent in real.parents if (identity := file_identity(parent)) is not None}


def input_written_by(output, inputs) -> str | None:
    """The input that writing ``output`` would destroy, or None: an input that is the same file
    (device and inode), or a folder of inputs that holds ``output`` when ``output`` is a log
    (a folder's run reads every log in it)."""
    target = file_identity(output)
    if target is None:
        return None
    for given in inputs:
        if given is None:
            continue
        identity = file_identity(given)
        if identity is None:
            continue
        if identity == target:
            return os.fspath(given)
        if os.path.isdir(given) and os.path.isfile(output) and identity in _folders_holding(output):
            from imuscope.core.errors import LogFormatError
            from imuscope.core.logs import detect_format

            try:
                detect_format(output)
            except LogFormatError:
                continue  # not a log: the folder's run would not read it
            return os.fspath(output)
    return None


def refuse_inputs_as_outputs(outputs, inputs) -> None:
    """OutputIsInput when any of ``outputs`` ((what, path) pairs, e.g. ("--out", "in.csv")) is
    one of ``inputs`` (paths; folders count for the logs they hold)."""
    inputs = [given for given in inputs if given is not None]
    for what, output in outputs:
        if output is None:
            continue
        victim = input_written_by(output, inputs)
        if victim is not None:
            same = "" if os.fspath(victim) == os.fspath(output) else f" (the same file as {victim})"
            raise OutputIsInput(
                f"{output}: {what} is an input of this command{same}; "
                f"writing it would destroy it: name another file"
            )
