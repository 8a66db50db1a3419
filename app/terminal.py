"""What a command prints, and how it stops: the two things every long-running command shares.

- :class:`PrintableStream` wraps stdout and stderr so that everything a command prints — a log
  header, a marker's note, a file name in an error message — reaches the terminal without its
  control characters or escape sequences (``imuscope.core.files.safe_text.printable``). JSON output is untouched
  in substance: its encoder already writes control characters as ``\\u`` escapes.
- :func:`interrupt_on_sigterm`: SIGTERM (``kill``, a service manager, a CI timeout) and SIGHUP (the
  terminal closed) end a command as Ctrl+C does, by KeyboardInterrupt, so files are flushed and closed and partial outputs
  removed by the same ``finally`` blocks; :func:`interrupted_status` is the exit status (130 for
  SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import contextlib
import signal
import sys

from imuscope.core.files.safe_text import printable


class PrintableStream:
    """A text stream passing every write through ``printable``; the rest is the wrapped stream's."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        self._stream.write(printable(text))
        return len(text)

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def __getattr__(self, name):
        return getattr(self._stream, name)


@contextlib.contextmanager
def printable_output():
    """stdout and stderr through PrintableStream while the block runs."""
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = PrintableStream(sys.stdout), PrintableStream(sys.stderr)
    try:
        yield
    finally:
        sys.stdout, sys.stderr = saved


STOPPING_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)
)
"""Signals that end a command as Ctrl+C does: ``kill``/a service manager, and a closed terminal."""


class Terminated(KeyboardInterrupt):
    """The KeyboardInterrupt that SIGTERM (or SIGHUP) raises; ``signum`` says which."""

    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__()
        self.signum = signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def interrupt_on_sigterm():
    """SIGTERM and SIGHUP raise Terminated (a KeyboardInterrupt) in the main thread while the block runs."""
    try:
        previous = {signum: signal.signal(signum, _raise_terminated) for signum in STOPPING_SIGNALS}
    except ValueError:  # not the main thread (a test calling a command from a worker): leave them
        yield
        return
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def interrupted_status(exc: BaseException) -> int:
    """128 + the signal that stopped the command (SIGINT's 130, SIGTERM's 143, SIGHUP's 129)."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))
