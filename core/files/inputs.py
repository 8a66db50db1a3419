"""What imuscope reads: regular files only, each read with a cap that does not trust ``st_size``.

A FIFO nobody writes to blocks ``open()`` forever; ``/dev/zero`` reports a size of 0 and never
ends; a socket cannot be opened at all. None of them is a log, a profile or a setup, so every
input is checked to be a regular file (symbolic links followed) before it is opened, and read
with a cap counted in the bytes actually read. Problems are LogFormatError naming the file.
"""

from __future__ import annotations

import os
import stat

from imuscope.core.errors import LogFormatError

KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """ "a regular file", "a FIFO (named pipe)", "a character device"… for an ``st_mode``."""
    if stat.S_ISREG(mode):
        return "a regular file"
    return next((name for test, name in KINDS if test(mode)), "not a regular file")


def check_regular_file(path) -> os.stat_result:
    """The file's stat when ``path`` is a regular file (links followed); else LogFormatError
    naming it and what it is (a FIFO, a device…): never opened, so never waited on."""
    try:
        info = os.stat(path)
    except OSError as exc:
        raise LogFormatError(path, f"cannot open: {exc.strerror or exc}") from exc
    if not stat.S_ISREG(info.st_mode):
        raise LogFormatError(path, f"is {file_kind(info.st_mode)}, not a file imuscope can read")
    return info


def open_regular(path):
    """``path`` opened for binary reading when it is a regular file; else LogFormatError naming
    what it is. Opened without waiting (``O_NONBLOCK``: a FIFO's open returns at once) and
    checked on the open descriptor, so a file swapped for a FIFO after a look cannot hang us."""
    check_regular_file(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except OSError as exc:
        raise LogFormatError(path, f"cannot open: {exc.strerror or exc}") from exc
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise LogFormatError(path, f"is {file_kind(mode)}, not a file imuscope can read")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_capped(path, max_bytes: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` (more: LogFormatError saying
    the limit). The cap counts what is read: a file growing while read, or lying about its size,
    cannot get past it."""
    try:
        with open_regular(path) as handle:
            data = handle.read(max_bytes + 1)
    except OSError as exc:
        raise LogFormatError(path, exc.strerror or str(exc)) from exc
    if len(data) > max_bytes:
        raise LogFormatError(path, f"too large for a {what} (more than {max_bytes:,} bytes)")
    return data
