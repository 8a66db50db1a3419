"""Write a CSV v1 log block by block (the layout and its decisions: ``imuscope.core.logs.csv_v1``)."""

from __future__ import annotations

import gzip
import os
import zlib

import numpy as np

from imuscope.core.logs.csvformat import format_rows
from imuscope.core.logs.base import format_header_value
from imuscope.core.logs.csv_v1 import (
    BASE_COLUMNS,
    FLAG_LETTERS,
    FLAGS_COLUMN,
    KNOWN_COLUMNS,
    MAGIC_LINE,
    SENSOR_FIELDS,
    TIME_COLUMN,
    TRUTH_COLUMN_LIST,
    TRUTH_COLUMNS,
)
from imuscope.core.files.safe_text import csv_text_cell
from imuscope.core.samples import SampleBlock

# digits after the point per column group (see imuscope.core.logs.csv_v1); extra numeric columns: %.9g
_DECIMALS = {
    TIME_COLUMN: 6,
    "acc": 6,
    "gyro": 4,
    "mag": 6,
    "true_quat": 8,
    "true_pos_m": 6,
    "moving": 0,
}


def _is_gzip_name(path) -> bool:
    return str(path).lower().endswith(".gz")


class CsvV1Writer:
    """Write a CSV v1 log, block by block.

    ``CsvV1Writer(path_or_textfile, header, truth=None, extra_columns=None, fsync=False)``

    - ``path_or_textfile``: a path (``.csv.gz`` → gzip) or an open text file (not closed by us).
    - ``header``: key → value for the ``# key: value`` lines, in order. Keys may not contain
      ``:`` or newlines.
    - The column header is written with the first non-empty block, which decides whether the
      ground-truth and which extra columns are present — unless ``truth`` (bool) and
      ``extra_columns`` are given, in which case it is written at once (a recording killed before
      its first sample then still leaves a readable, empty log).
    - ``flush()`` pushes everything written so far to the OS (gzip: a sync flush, so the
      compressed file is readable up to this point); with ``fsync=True`` also to the disk.
    - ``bytes_written`` counts CSV text bytes (before compression); ``samples_written`` rows.
    """

    def __init__(
        self,
        path_or_textfile,
        header: dict | None = None,
        truth: bool | None = None,
        extra_columns=None,
        fsync: bool = False,
    ):
        self.fsync = fsync
        self.bytes_written = 0
        self.samples_written = 0
        self._closed = False
        self._owns_file = False
        self._binary = False
        if hasattr(path_or_textfile, "write"):
            self._file = path_or_textfile
            self.path = getattr(path_or_textfile, "name", "<stream>")
        else:
            self.path = os.fspath(path_or_textfile)
            if _is_gzip_name(self.path):
                self._file = gzip.open(self.path, "wb", compresslevel=6)
            else:
                self._file = open(self.path, "wb")
            self._owns_file = True
            self._binary = True
        self._columns: list[str] | None = None
        self._truth = False
        self._extra: list[str] = []
        lines = [MAGIC_LINE]
        for key, value in (header or {}).items():
            key = str(key).strip()
            if not key or ":" in key or "\n" in key or "\r" in key:
                raise ValueError(
                    f"header key {key!r} must be non-empty text without ':' or newlines"
                )
            lines.append(f"# {key}: {format_header_value(value)}")
        self._write_text("\n".join(lines) + "\n")
        if truth is not None:
            self._set_columns(bool(truth), list(extra_columns or ()))

    # --- columns ---------------------------------------------------------------------------
    @property
    def columns(self) -> list[str] | None:
        """The column names, once the column header has been written."""
        return None if self._columns is None else list(self._columns)

    def _set_columns(self, truth: bool, extra: list[str]) -> None:
        for name in extra:
            if name in KNOWN_COLUMNS or "," in name or "\n" in name or not name.strip():
                raise ValueError(
                    f"extra column name {name!r} is reserved or not a valid column name"
                )
        self._truth = truth
        self._extra = list(extra)
        self._columns = (
            list(BASE_COLUMNS)
            + (list(TRUTH_COLUMN_LIST) if truth else [])
            + self._extra
            + [FLAGS_COLUMN]
        )
        self._write_text(",".join(self._columns) + "\n")

    # --- writing ---------------------------------------------------------------------------
    def _write_text(self, text) -> None:
        """Write ``text`` (str, or bytes already UTF-8 encoded)."""
        if self._closed:
            raise ValueError(f"{self.path}: write to a closed log writer")
        if isinstance(text, bytes):
            data = text
            if not self._binary:
                text = data.decode("utf-8")
        else:
            data = text.encode("utf-8")
        self._file.write(data if self._binary else text)
        self.bytes_written += len(data)

    def write(self, block: SampleBlock) -> None:
        """Append the block's rows (whole lines only)."""
        n = len(block)
        if n == 0:
            return
        if self._columns is None:
            self._set_columns(block.has_truth, list(block.extra))
        self._write_text(self._format_rows(block))
        self.samples_written += n

    def _format_rows(self, block: SampleBlock) -> bytes:
        """The block's rows as CSV text (UTF-8): numbers by ``imuscope.core.logs.csvformat`` with printf's
        text (``_DECIMALS``; negative zero kept, as ``%.6f`` prints it), extras ``%.9g``."""
        n = len(block)
        columns = [np.asarray(block.time_s, dtype=float)]
        decimals = [_DECIMALS[TIME_COLUMN]]
        for sensor, name in SENSOR_FIELDS.items():
            columns += list(np.asarray(getattr(block, name), dtype=float).T)
            decimals += [_DECIMALS[sensor]] * 3
        if self._truth:
            for name, cols in TRUTH_COLUMNS.items():
                value = getattr(block, name)
                if value is None:
                    value = np.full((n, len(cols)), np.nan)
                columns += list(np.asarray(value, dtype=float).reshape(n, len(cols)).T)
                decimals += [_DECIMALS[name]] * len(cols)
        for name in self._extra:
            columns.append(self._extra_cells(block.extra.get(name), n))
            decimals.append(None)
        columns.append(self._flags(block))
        decimals.append(None)
        return format_rows(columns, decimals, negative_zero=True)

    @staticmethod
    def _extra_cells(column, n: int) -> np.ndarray:
        """An extra column as text cells: numbers ``%.9g`` (NaN/inf empty), text sanitised so it
        cannot break the row (a cell that reads ``nan`` is empty, like a NaN) nor run as a
        spreadsheet formula (imuscope.core.files.safe_text.csv_text_cell)."""
        if column is None:
            return np.zeros(n, "S1")
        column = np.asarray(column)
        if column.dtype.kind in "biuf":
            cells = [
                ("%.9g" % v if v - v == 0 else "") for v in column.astype(float).reshape(n).tolist()
            ]
        else:
            cells = [
                csv_text_cell(str(v).replace(",", ";").replace("\n", " ").replace("\r", " "))
                for v in column.reshape(n)
            ]
            cells = ["" if c == "nan" else c for c in cells]
        return np.array([c.encode("utf-8") for c in cells], dtype="S")

    @staticmethod
    def _flags(block: SampleBlock) -> np.ndarray:
        """(N,) 3-byte text cells: the letter of each group whose values are present but not
        valid, in a g m order (NUL where a letter is absent; NUL bytes are dropped on output)."""
        n = len(block)
        letters = np.zeros((n, len(SENSOR_FIELDS)), np.uint8)
        for k, (sensor, name) in enumerate(SENSOR_FIELDS.items()):
            present = np.all(np.isfinite(getattr(block, name)), axis=1)
            flagged = present & ~getattr(block, f"{sensor}_valid")
            letters[flagged, k] = ord(FLAG_LETTERS[sensor])
        return letters.view(f"S{len(SENSOR_FIELDS)}").reshape(n)

    def flush(self) -> None:
        """Make everything written so far readable by another process (and durable with fsync)."""
        if self._closed:
            return
        if isinstance(self._file, gzip.GzipFile):
            self._file.flush(zlib.Z_SYNC_FLUSH)
        else:
            self._file.flush()
        if self.fsync:
            try:
                os.fsync(self._file.fileno())
            except (OSError, AttributeError, ValueError):
                pass  # streams without a file descriptor (StringIO) cannot be synced

    def close(self) -> None:
        """Write the column header if no block came, flush and close. Idempotent."""
        if self._closed:
            return
        try:
            if self._columns is None:
                self._set_columns(False, [])
            self.flush()
        finally:
            self._closed = True
            if self._owns_file:
                self._file.close()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "CsvV1Writer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def write_log(path, block: SampleBlock, header: dict | None = None) -> None:
    """Write a whole block as a CSV v1 log (convenience for conversions and tests)."""
    with CsvV1Writer(path, header) as writer:
        writer.write(block)
