"""Comma-separated rows → float arrays, fast, with errors that name the line and the column.

The fast path hands a whole chunk of lines to numpy's C parser (``np.loadtxt``) after turning
empty cells into ``nan`` (one vectorised pass over the bytes); a CSV v1 log reads at ~490 k
rows/s, of which numpy's parser is two thirds. When numpy refuses a chunk, the chunk is parsed
again cell by cell in Python, which either finds the exact line, column and value to report or
(for columns we only keep, not understand) turns the text into NaN with a warning.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.textio import LineChunk


@dataclass
class ParsedRows:
    """values (n, ncols) float (NaN where a cell is empty or a text column); texts: column index →
    list of n stripped strings, or None when every cell of that text column was empty;
    line_numbers (n,) 1-based line of each row."""

    values: np.ndarray
    texts: dict
    line_numbers: np.ndarray


# a line that is blank, a comment, or starts with blanks: one regex pass (four ``in`` tests of
# the chunk took eight times as long)
_ODD_LINE_START = re.compile(r"\n[\n# \t]")
_EMPTY_CELL = re.compile(r",[,\n]|\n,")  # inside the text; its two ends are tested apart


def _short(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[:limit] + "…"


class RowParser:
    """Parse chunks of data lines of a file whose column header is ``columns``.

    text_columns: indices holding text (e.g. CSV v1's ``flags``); lenient_columns: indices of
    numeric columns where text is tolerated (becomes NaN, one warning per column); every other
    column must hold numbers or be empty.
    """

    def __init__(self, path, columns, text_columns=(), lenient_columns=(), warn=None):
        self.path = str(path)
        self.columns = list(columns)
        self.ncols = len(self.columns)
        self.text_columns = sorted(set(text_columns))
        self.lenient_columns = set(lenient_columns)
        self._warn = warn or (lambda message: None)
        # The fast path handles no text column or one text column in last place.
        self._fast = not self.text_columns or self.text_columns == [self.ncols - 1]

    # --- public ----------------------------------------------------------------------------
    def parse(self, chunk: LineChunk) -> ParsedRows:
        text, count, numbers = self._data_text(chunk)
        if count == 0:
            return ParsedRows(
                np.zeros((0, self.ncols)), {j: None for j in self.text_columns}, np.zeros(0, int)
            )
        if numbers is None:
            numbers = np.arange(chunk.first_line, chunk.first_line + count)
        if self._fast:
            parsed = self._parse_fast(text, count, numbers)
            if parsed is not None:
                return parsed
        return self._parse_slow(text.split("\n"), numbers)

    # --- lines -----------------------------------------------------------------------------
    def _data_text(self, chunk: LineChunk):
        """Drop blank and comment lines and a truncated last line: (text, line count, numbers|None)."""
        text, count, numbers = chunk.text, chunk.count, None
        if not text or text[0] in "#\n \t" or text.endswith("\n") or _ODD_LINE_START.search(text):
            kept = [
                (line, chunk.first_line + i)
                for i, line in enumerate(chunk.lines)
                if line.strip() and not line.lstrip().startswith("#")
            ]
            text = "\n".join(line for line, _ in kept)
            count = len(kept)
            numbers = np.array([number for _, number in kept], dtype=int)
        if not chunk.complete_last and count:
            last_number = int(numbers[-1]) if numbers is not None else chunk.first_line + count - 1
            cut = text.rfind("\n")
            last = text[cut + 1 :]
            if (
                last_number == chunk.first_line + chunk.count - 1
                and last.count(",") < self.ncols - 1
            ):
                self._warn(
                    f"{self.path}:{last_number}: last line is incomplete "
                    f"({last.count(',') + 1} of {self.ncols} cells, no newline); dropped"
                )
                text = text[:cut] if cut >= 0 else ""
                count -= 1
                if numbers is not None:
                    numbers = numbers[:-1]
        return text, count, numbers

    # --- fast path -------------------------------------------------------------------------
    def _parse_fast(self, text: str, n: int, numbers) -> ParsedRows | None:
        texts = {}
        ncols_numeric = self.ncols
        parsed_columns = self.ncols  # an all-empty text column is parsed (as NaN), then blanked
        if self.text_columns:  # one text column, last: split it off unless every cell is empty
            ncols_numeric -= 1
            if text.count(",\n") + text.endswith(",") == n:
                texts[self.ncols - 1] = None
            else:
                parsed_columns -= 1
                heads, tails = [], []
                for line in text.split("\n"):
                    head, comma, tail = line.rpartition(",")
                    if not comma:
                        return None
                    heads.append(head)
                    tails.append(tail.strip())
                texts[self.ncols - 1] = tails if any(tails) else None
                text = "\n".join(heads)
        if ncols_numeric == 0:
            return None
        if parsed_columns > 1 and (
            text.startswith(",") or text.endswith(",") or _EMPTY_CELL.search(text)
        ):
            text = _fill_empty_cells(text)
        try:
            values = np.loadtxt(
                io.StringIO(text), delimiter=",", comments=None, ndmin=2, dtype=float
            )
        except Exception:  # noqa: BLE001 — any refusal means "look closer", never a crash
            return None
        if values.shape != (n, parsed_columns):
            return None
        if self.text_columns:
            if parsed_columns == self.ncols:
                values[:, -1] = np.nan  # the text column, empty in every row
            else:
                values = np.concatenate([values, np.full((n, 1), np.nan)], axis=1)
        return ParsedRows(values, texts, numbers)

    # --- slow path -------------------------------------------------------------------------
    def _parse_slow(self, lines, numbers) -> ParsedRows:
        n = len(lines)
        values = np.full((n, self.ncols), np.nan)
        texts = {j: [] for j in self.text_columns}
        text_set = set(self.text_columns)
        for row, line in enumerate(lines):
            cells = line.split(",")
            if len(cells) != self.ncols:
                raise LogFormatError(
                    self.path,
                    f"expected {self.ncols} cells ({','.join(self.columns)}), found {len(cells)}",
                    line=int(numbers[row]),
                )
            for j, cell in enumerate(cells):
                cell = cell.strip()
                if j in text_set:
                    texts[j].append(cell)
                    continue
                if not cell:
                    continue
                try:
                    values[row, j] = float(cell)
                except ValueError:
                    if j in self.lenient_columns:
                        self._warn(
                            f"{self.path}: column {self.columns[j]!r} holds text "
                            f"(e.g. {_short(cell)!r} on line {int(numbers[row])}); kept as NaN"
                        )
                        continue
                    raise LogFormatError(
                        self.path,
                        f"{_short(cell)!r} is not a number",
                        line=int(numbers[row]),
                        column=self.columns[j],
                    ) from None
        texts = {j: (cells if any(cells) else None) for j, cells in texts.items()}
        return ParsedRows(values, texts, numbers)


_NAN = np.frombuffer(b"nan", np.uint8)


def _fill_empty_cells(text: str) -> str:
    """``nan`` in every empty cell (numpy's parser refuses empty fields): one vectorised pass
    over the bytes instead of a chain of ``str.replace`` copies (a third of the read time)."""
    raw = np.frombuffer(("\n" + text + "\n").encode(), np.uint8)
    separator = (raw == 44) | (raw == 10)  # ',' or '\n'
    # a cell is empty where a separator follows a separator (blank lines were dropped before)
    empty = np.flatnonzero(separator[:-1] & separator[1:]) + 1
    filled = np.insert(raw, np.repeat(empty, 3), np.tile(_NAN, len(empty)))
    return filled[1:-1].tobytes().decode()


def check_time(
    path, time_s: np.ndarray, line_numbers: np.ndarray, previous_time: float | None, column: str
) -> np.ndarray:
    """Every time finite and non-decreasing (equal times allowed), continuing from previous_time."""
    bad = ~np.isfinite(time_s)
    if bad.any():
        i = int(np.argmax(bad))
        what = "empty" if np.isnan(time_s[i]) else "infinite"
        raise LogFormatError(
            path,
            f"time is {what} (every row needs a time)",
            line=int(line_numbers[i]),
            column=column,
        )
    steps = np.diff(time_s, prepend=time_s[0] if previous_time is None else previous_time)
    if (steps < 0).any():
        i = int(np.argmax(steps < 0))
        before = time_s[i - 1] if i > 0 else previous_time
        raise LogFormatError(
            path,
            f"time goes backwards: {time_s[i]:.6f} s after {before:.6f} s",
            line=int(line_numbers[i]),
            column=column,
        )
    return time_s


def stream_blocks(source, parser: RowParser, to_block, chunk_samples: int):
    """Blocks from a LineSource: parse each chunk, convert with ``to_block(rows, previous_time)``.

    When a chunk holds a bad line, the rows before it are yielded first and then the error is
    raised, so a replay or a conversion keeps everything up to the problem.
    """
    previous_time = None
    while True:
        chunk = source.read(chunk_samples)
        if chunk is None:
            return
        try:
            rows = parser.parse(chunk)
            if not len(rows.line_numbers):
                continue
            block = to_block(rows, previous_time)
        except LogFormatError as error:
            if (
                error.line is not None
                and chunk.first_line < error.line < chunk.first_line + chunk.count
            ):
                before = LineChunk(chunk.lines[: error.line - chunk.first_line], chunk.first_line)
                rows = parser.parse(before)  # an earlier problem in these lines is raised instead
                if len(rows.line_numbers):
                    yield to_block(rows, previous_time)
            raise
        previous_time = float(block.time_s[-1])
        yield block
