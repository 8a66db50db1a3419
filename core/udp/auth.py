"""A shared key for the UDP stream: each datagram signed with HMAC-SHA256, so a receiver takes
only what a holder of the key sent.

Wire format (docs/udp.md): the message is a JSON object ``{…}``; its signed form replaces the
closing brace by a last member holding the tag of the bytes before it::

    {"seq": 41, "timestamp": 0.168, …, "hmac": "<64 lowercase hex digits>"}
    tag = HMAC-SHA256(key, b'{"seq": 41, "timestamp": 0.168, …}')   # the message as it was, brace included

so a signed datagram stays one JSON object (PlotJuggler still plots it) and the receiver checks
the bytes it got, not a re-encoding of them. The tag authenticates; it does not encrypt, and a
datagram recorded and sent again is a repeat, which the receiver's sequence check drops.

The key file: its bytes without leading or trailing whitespace (``openssl rand -hex 32 > KEY``),
16 to 4096 bytes; a file anyone else on the machine can read or replace is used with a warning.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

MIN_KEY_BYTES = 16  # 128 bits, what HMAC-SHA256 needs to be no weaker than its tag
MAX_KEY_FILE_BYTES = 4096
TAG_HEX_DIGITS = 64
_PREFIX = b', "hmac": "'
_SUFFIX = b'"}'
SIGNED_EXTRA_BYTES = (
    len(_PREFIX) + TAG_HEX_DIGITS + len(_SUFFIX) - 1
)  # what signing adds to a message


class KeyFileError(ValueError):
    """A key file that cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class SharedKey:
    key: bytes = field(repr=False)
    path: str
    warnings: tuple[str, ...] = ()


def read_key_file(path) -> SharedKey:
    """The key in ``path``; KeyFileError for a file that is not a regular, readable file of 16 to
    4096 bytes of key. Read with a cap (a FIFO or /dev/zero is refused, not waited on)."""
    path = Path(path)
    try:  # non-blocking, so opening a FIFO does not wait for a writer; checked once open
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise KeyFileError(f"{path}: cannot read the key file: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise KeyFileError(f"{path}: the key file is not a regular file")
        data = os.read(fd, MAX_KEY_FILE_BYTES + 1)
    except OSError as exc:
        raise KeyFileError(f"{path}: cannot read the key file: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) > MAX_KEY_FILE_BYTES:
        raise KeyFileError(
            f"{path}: a key file holds at most {MAX_KEY_FILE_BYTES} bytes; this is longer"
        )
    key = data.strip()
    if len(key) < MIN_KEY_BYTES:
        raise KeyFileError(
            f"{path}: the key is {len(key)} bytes; it needs at least {MIN_KEY_BYTES} "
            "(e.g. openssl rand -hex 32 > KEYFILE)"
        )
    warnings = []
    if info.st_mode & (stat.S_IROTH | stat.S_IWOTH | stat.S_IWGRP):
        warnings.append(
            f"{path}: other users of this machine can read or change the key "
            f"(mode {stat.S_IMODE(info.st_mode):04o}): chmod 600 {path}"
        )
    return SharedKey(key, str(path), tuple(warnings))


def _tag(key: bytes, message: bytes) -> bytes:
    return hmac.new(key, message, hashlib.sha256).hexdigest().encode("ascii")


def sign(message: bytes, key: bytes) -> bytes:
    """``message`` (a JSON object's UTF-8 bytes, ending in ``}``) with its ``"hmac"`` member."""
    if not message.endswith(b"}"):
        raise ValueError("only a JSON object can be signed")
    return message[:-1] + _PREFIX + _tag(key, message) + _SUFFIX


def verify(datagram: bytes, key: bytes) -> bytes | None:
    """The message ``datagram`` signed, when its tag is right under ``key``; None otherwise."""
    tail = len(_PREFIX) + TAG_HEX_DIGITS + len(_SUFFIX)
    if len(datagram) <= tail or not datagram.endswith(_SUFFIX):
        return None
    body, prefix, tag = (
        datagram[:-tail],
        datagram[-tail : -tail + len(_PREFIX)],
        datagram[-TAG_HEX_DIGITS - 2 : -2],
    )
    if prefix != _PREFIX:
        return None
    message = body + b"}"
    return message if hmac.compare_digest(tag, _tag(key, message)) else None
