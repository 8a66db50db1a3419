"""Byte streams and line chunks for the text log readers, with bounded memory.

Everything a text reader needs below the CSV level:

- :func:`open_bytes` opens a file as a binary stream, transparently decompressing gzip (told
  from the magic bytes, not the extension). Its gzip decoder is *lenient at the end*: a stream
  cut short (a recording killed mid-write, flushed with ``Z_SYNC_FLUSH``) yields everything up
  to the cut and records a warning, where :mod:`gzip` would raise ``EOFError``.
- :class:`LineSource` reads whole lines in chunks. It never holds more than one chunk plus one
  line in memory and refuses a line longer than ``MAX_LINE_BYTES`` (so a 2 GB file without
  newlines is an error, not an out-of-memory). Line numbers are 1-based, as editors count.
"""

from __future__ import annotations

import io
import zlib

from imuscope.core.errors import LogFormatError

GZIP_MAGIC = b"\x1f\x8b"
READ_BLOCK_BYTES = 1 << 20
MAX_LINE_BYTES = 1 << 20  # a CSV v1 row is ~100 bytes; a megabyte line is not a log line
MAX_FILLS_PER_READ = 16  # so one chunk of lines holds at most ~16 MB of text


class LenientGzipReader(io.RawIOBase):
    """Decompress a (possibly multi-member, possibly truncated) gzip stream, read-only.

    A truncated stream ends quietly where the data ends; ``truncated`` tells it happened.
    Corrupt data raises :class:`LogFormatError`. Output per ``read`` is bounded, so a gzip bomb
    costs time, not memory.
    """

    def __init__(self, raw, path):
        super().__init__()
        self._raw = raw
        self._path = path
        self._decoder = zlib.decompressobj(wbits=31)
        self._pending = b""  # compressed input not yet given to the decoder
        self._raw_eof = False
        self._member_done = False
        self.truncated = False

    def readable(self) -> bool:
        return True

    def _decode(self, data: bytes, limit: int) -> bytes:
        try:
            return self._decoder.decompress(data, limit)
        except zlib.error as exc:
            raise LogFormatError(self._path, f"corrupt gzip data ({exc})") from exc

    def read(self, size: int = -1) -> bytes:
        limit = READ_BLOCK_BYTES if size is None or size < 0 else max(1, size)
        while True:
            if self._decoder.eof:
                # End of one gzip member; another may follow (concatenated members are valid gzip).
                rest = self._decoder.unused_data + self._pending
                self._pending = b""
                if not rest and not self._raw_eof:
                    rest = self._raw.read(READ_BLOCK_BYTES)
                    self._raw_eof = not rest
                rest = rest.lstrip(b"\0")  # zero padding after a member is tolerated by gzip too
                if not rest:
                    return b""
                self._decoder = zlib.decompressobj(wbits=31)
                self._pending = rest
            data = self._decoder.unconsumed_tail or self._pending
            self._pending = b""
            if not data:
                if self._raw_eof:
                    self.truncated = True
                    tail = self._decoder.flush() if not self._decoder.eof else b""
                    return tail[:limit]
                data = self._raw.read(READ_BLOCK_BYTES)
                if not data:
                    self._raw_eof = True
                    continue
            out = self._decode(data, limit)
            if out:
                return out

    def readinto(self, buffer) -> int:
        data = self.read(len(buffer))
        buffer[: len(data)] = data
        return len(data)

    def close(self) -> None:
        if not self.closed:
            self._raw.close()
        super().close()


def open_bytes(path):
    """A binary stream over the file's content (gzip decompressed). Raises LogFormatError on OSError."""
    from imuscope.core.files.inputs import open_regular

    raw = open_regular(path)  # a FIFO, a device: LogFormatError naming it
    magic = raw.read(2)
    raw.seek(0)
    if magic == GZIP_MAGIC:
        return LenientGzipReader(raw, path)
    return raw


def read_head(path, size: int = 65536) -> bytes:
    """The first ``size`` bytes of the (decompressed) content, for format detection."""
    stream = open_bytes(path)
    try:
        chunks, total = [], 0
        while total < size:
            data = stream.read(size - total)
            if not data:
                break
            chunks.append(data)
            total += len(data)
        return b"".join(chunks)
    finally:
        stream.close()


class LineChunk:
    """Consecutive lines of a file, without their newlines.

    text: the lines joined by ``\\n``; count: how many; first_line: 1-based number of the first;
    complete_last: False when the last line ended at the end of the file without a newline
    (possibly cut short by a crash). ``lines`` is the list, made on first use.
    """

    __slots__ = ("text", "count", "first_line", "complete_last", "_lines")

    def __init__(
        self, lines_or_text, first_line: int, complete_last: bool = True, count: int | None = None
    ):
        if isinstance(lines_or_text, str):
            self.text = lines_or_text
            self._lines = None
            self.count = count if count is not None else lines_or_text.count("\n") + 1
        else:
            self._lines = list(lines_or_text)
            self.text = "\n".join(self._lines)
            self.count = len(self._lines)
        self.first_line = first_line
        self.complete_last = complete_last

    @property
    def lines(self) -> list[str]:
        if self._lines is None:
            self._lines = self.text.split("\n")
        return self._lines


class LineSource:
    """Whole lines from a binary stream, ``n`` at a time, decoded as UTF-8.

    Undecodable bytes become U+FFFD, so they surface as "text in a number column" at the right
    line instead of an anonymous decode error. ``\\r\\n`` line ends are accepted.
    """

    def __init__(self, stream, path, first_line: int = 1):
        self._stream = stream
        self._path = path
        self._lines: list[bytes] = []  # complete lines read ahead, oldest first
        self._index = 0
        self._rest = b""  # bytes after the last newline seen
        self._eof = False
        self.next_line = first_line

    def _fill(self) -> None:
        data = self._stream.read(READ_BLOCK_BYTES)
        if not data:
            self._eof = True
            return
        parts = (self._rest + data).split(b"\n")
        self._rest = parts.pop()
        if len(self._rest) > MAX_LINE_BYTES:
            raise LogFormatError(
                self._path,
                f"line longer than {MAX_LINE_BYTES} bytes (not a log line)",
                line=self.next_line + len(self._lines) - self._index + len(parts),
            )
        self._lines = self._lines[self._index :] + parts
        self._index = 0

    def read(self, n: int) -> LineChunk | None:
        """Up to ``n`` lines, or None at the end of the file."""
        fills = 0
        # At most MAX_FILLS_PER_READ reads per chunk: with very long lines a chunk holds fewer
        # than n lines rather than n megabytes each.
        while len(self._lines) - self._index < n and not self._eof and fills < MAX_FILLS_PER_READ:
            self._fill()
            fills += 1
        taken = self._lines[self._index : self._index + n]
        self._index += len(taken)
        complete = True
        if len(taken) < n and self._eof and self._rest and self._index >= len(self._lines):
            taken.append(self._rest)
            self._rest = b""
            complete = False
        if not taken:
            return None
        text = b"\n".join(taken).decode("utf-8", errors="replace")
        if "\r" in text:  # CRLF files: the CR is part of each line's bytes
            text = text.replace("\r\n", "\n")
            if text.endswith("\r"):
                text = text[:-1]
        chunk = LineChunk(text, self.next_line, complete, count=len(taken))
        self.next_line += len(taken)
        return chunk

    def skip(self, n: int) -> None:
        """Consume ``n`` lines (e.g. a header already parsed)."""
        while n > 0:
            chunk = self.read(n)
            if chunk is None:
                return
            n -= chunk.count

    def readline(self) -> tuple[str, bool] | None:
        """One line and whether it ended with a newline, or None at the end."""
        chunk = self.read(1)
        if chunk is None:
            return None
        return chunk.lines[0], chunk.complete_last

    @property
    def at_eof(self) -> bool:
        return self._eof and not self._rest and self._index >= len(self._lines)
