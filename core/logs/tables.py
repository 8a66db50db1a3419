"""Small delimited tables (one sensor's CSV of an export) → column names and a float array.

The exports imuscope imports write one header line (or two), then numbers. The whole table is
parsed at once by numpy's C parser (``np.loadtxt``: ``"`` quotes, any delimiter); empty cells
become NaN; a cell that is not a number is reported with its line and column. Decimal commas
(phyphox's "semicolon, decimal comma" export) are turned into points when the delimiter is ``;``
or a tab.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass

import numpy as np

from imuscope.core.errors import LogFormatError


MAX_TABLE_BYTES = 1 << 30  # a table is read whole: beyond 1 GiB it is no sensor export


def read_text(path) -> str:
    """A text file whole (gzip decompressed), as UTF-8 with U+FFFD for bad bytes; LogFormatError
    if it cannot be read or is larger than MAX_TABLE_BYTES."""
    from imuscope.core.logs.textio import read_head

    data = read_head(path, MAX_TABLE_BYTES + 1)
    if len(data) > MAX_TABLE_BYTES:
        raise LogFormatError(path, f"larger than {MAX_TABLE_BYTES >> 20} MB: not read whole")
    return data.decode("utf-8", errors="replace").lstrip("\ufeff")


@dataclass
class Table:
    """columns: header names (quotes and blanks stripped); values (n, ncols) float, NaN where
    empty; first_line: the 1-based line of the first data row."""

    columns: list
    values: np.ndarray
    first_line: int

    def column(self, name: str) -> np.ndarray:
        return self.values[:, self.columns.index(name)]

    def index(self, name: str) -> int | None:
        lowered = [c.lower() for c in self.columns]
        return lowered.index(name.lower()) if name.lower() in lowered else None


def sniff_delimiter(header_line: str) -> str:
    """The delimiter of a header line: tab, ``;`` or ``,`` (whichever splits it most)."""
    counts = {d: header_line.count(d) for d in ("\t", ";", ",")}
    return max(counts, key=counts.get) if max(counts.values()) else ","


def split_header(line: str, delimiter: str) -> list[str]:
    return [cell.strip().strip('"').strip() for cell in line.rstrip("\r\n").split(delimiter)]


_NUMBER = re.compile(
    r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.IGNORECASE
)


def parse_table(
    text: str,
    where: str,
    header_lines: int = 1,
    delimiter: str | None = None,
    comment: str | None = None,
    names_line: int | None = None,
) -> Table:
    """The table in ``text`` (``header_lines`` lines of header; line ``names_line`` of them, from 1,
    names the columns: the last by default).

    ``comment``: lines starting with it are skipped before the header (Xsens ``//``)."""
    lines = text.splitlines()
    start = 0
    if comment:
        while start < len(lines) and (lines[start].startswith(comment) or not lines[start].strip()):
            start += 1
    if len(lines) < start + header_lines:
        raise LogFormatError(where, "no column header", line=start + 1)
    header = lines[start + (names_line or header_lines) - 1]
    delimiter = delimiter or sniff_delimiter(header)
    columns = split_header(header, delimiter)
    while columns and not columns[-1]:
        columns.pop()  # a trailing delimiter
    first = start + header_lines
    body = [line for line in lines[first:] if line.strip()]
    if not body:
        return Table(columns, np.zeros((0, len(columns))), first + 1)
    if delimiter in ";\t" and "," in body[0]:
        body = [line.replace(",", ".") for line in body]
    ncols = len(columns)
    try:
        values = np.loadtxt(
            io.StringIO("\n".join(body)),
            delimiter=delimiter,
            quotechar='"',
            ndmin=2,
            usecols=range(ncols),
            dtype=float,
            converters=lambda cell: float(cell) if cell.strip() else np.nan,
        )
    except (ValueError, IndexError):
        values = _parse_slowly(lines, first, delimiter, columns, where)
    return Table(columns, values, first + 1)


def _parse_slowly(lines, first: int, delimiter: str, columns, where: str) -> np.ndarray:
    """Cell by cell, to name the line and column of what numpy refused."""
    rows = []
    for number, line in enumerate(lines[first:], start=first + 1):
        if not line.strip():
            continue
        cells = [c.strip().strip('"') for c in line.split(delimiter)]
        if delimiter in ";\t":
            cells = [c.replace(",", ".") for c in cells]
        row = []
        for j, name in enumerate(columns):
            cell = cells[j] if j < len(cells) else ""
            if not cell:
                row.append(np.nan)
            elif _NUMBER.match(cell):
                row.append(float(cell))
            else:
                raise LogFormatError(
                    where, f"{cell[:40]!r} is not a number", line=number, column=name
                )
        rows.append(row)
    return np.array(rows, dtype=float).reshape(-1, len(columns))
