"""Read a CSV v1 log in blocks, plain or gzip, from the start or from a time (the layout and its
decisions: ``imuscope.core.logs.csv_v1``)."""

from __future__ import annotations

import io
import os
import re
from typing import Iterator

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import BaseLogReader, parse_header_value
from imuscope.core.logs.csv_v1 import (
    FLAG_LETTERS,
    FLAGS_COLUMN,
    KNOWN_COLUMNS,
    MAGIC_LINE,
    SENSOR_COLUMNS,
    SENSOR_FIELDS,
    TIME_COLUMN,
    TRUTH_COLUMNS,
)
from imuscope.core.logs.csvparse import RowParser, check_time, stream_blocks
from imuscope.core.logs.textio import LineSource, open_bytes
from imuscope.core.samples import SampleBlock

_MAGIC_RE = re.compile(r"^#\s*imuscope\s+log\s+v(\S+)\s*$", re.IGNORECASE)


def parse_column_header(path, line: str, line_number: int) -> list[str]:
    columns = [cell.strip() for cell in line.split(",")]
    seen = set()
    for name in columns:
        if name in seen and name:
            raise LogFormatError(
                path, f"column {name!r} appears twice in the column header", line=line_number
            )
        seen.add(name)
    if TIME_COLUMN not in columns:
        raise LogFormatError(
            path,
            f"no {TIME_COLUMN!r} column in the column header (found: {_short_list(columns)})",
            line=line_number,
        )
    for group in list(SENSOR_COLUMNS.values()) + list(TRUTH_COLUMNS.values()):
        present = [name for name in group if name in seen]
        if present and len(present) != len(group):
            missing = [name for name in group if name not in seen]
            raise LogFormatError(
                path,
                f"incomplete column group: has {', '.join(present)} but not {', '.join(missing)}",
                line=line_number,
            )
    return columns


def _short_list(columns, limit: int = 8) -> str:
    text = ", ".join(repr(c) for c in columns[:limit])
    return text + (", …" if len(columns) > limit else "")


class CsvV1Reader(BaseLogReader):
    """Stream a CSV v1 log (plain or gzip). Parses the header at construction (errors early)."""

    format = "csv-v1"

    def __init__(self, path):
        super().__init__(path)
        self._read_header()

    def _read_header(self) -> None:
        stream = open_bytes(self.path)
        try:
            source = LineSource(stream, self.path)
            seen_magic = False
            any_line = False
            while True:
                item = source.readline()
                if item is None:
                    if not any_line:
                        raise LogFormatError(self.path, "empty file")
                    raise LogFormatError(
                        self.path,
                        "no column header line (the file holds only "
                        "metadata: a recording that never got a sample?)",
                        line=source.next_line - 1,
                    )
                line, _ = item
                number = source.next_line - 1
                if number == 1:
                    line = line.lstrip("\ufeff")
                stripped = line.strip()
                if not stripped:
                    continue
                any_line = True
                if stripped.startswith("#"):
                    match = _MAGIC_RE.match(stripped)
                    if match and not seen_magic:
                        if match.group(1) != "1":
                            raise LogFormatError(
                                self.path,
                                f"imuscope log version v{match.group(1)} is not "
                                f"supported (this reader knows v1)",
                                line=number,
                            )
                        seen_magic = True
                        continue
                    key, colon, value = stripped[1:].partition(":")
                    if colon and key.strip():
                        self.header[key.strip()] = parse_header_value(value)
                    continue
                self.columns = parse_column_header(self.path, line, number)
                self._data_first_line = number + 1
                break
            if not seen_magic:
                self.warn(
                    f"{self.path}: no '{MAGIC_LINE}' line; read as CSV v1 from its column header"
                )
        finally:
            stream.close()
        index = {name: j for j, name in enumerate(self.columns)}
        self._index = index
        self._sensor_index = {
            s: [index[c] for c in cols] for s, cols in SENSOR_COLUMNS.items() if cols[0] in index
        }
        self._truth_index = {
            f: [index[c] for c in cols] for f, cols in TRUTH_COLUMNS.items() if cols[0] in index
        }
        self._flags_index = index.get(FLAGS_COLUMN)
        self.extra_columns = [c for c in self.columns if c not in KNOWN_COLUMNS and c]
        self._extra_index = {c: index[c] for c in self.extra_columns}
        text_columns = [self._flags_index] if self._flags_index is not None else []
        text_columns += [
            j for j, c in enumerate(self.columns) if not c
        ]  # unnamed columns: ignored text
        self._text_columns = text_columns

    def _iter_chunks(
        self, chunk_samples: int, start_s: float | None = None
    ) -> Iterator[SampleBlock]:
        stream = open_bytes(self.path)
        try:
            start = self._seek_point(stream, start_s) if start_s is not None else None
            if start is None:
                source = LineSource(stream, self.path)
                source.skip(self._data_first_line - 1)  # metadata and column header, parsed already
            else:
                offset, line_number = start
                stream.seek(offset)
                source = LineSource(stream, self.path, first_line=line_number)
            parser = RowParser(
                self.path,
                self.columns,
                self._text_columns,
                lenient_columns=self._extra_index.values(),
                warn=self.warn,
            )
            yield from stream_blocks(source, parser, self._to_block, chunk_samples)
            if getattr(stream, "truncated", False):
                self.warn(
                    f"{self.path}: gzip stream ends without its end marker (recording cut short); "
                    f"read up to the last complete line"
                )
        finally:
            stream.close()

    # --- random access (plain files only; gzip cannot seek cheaply) -------------------------
    def _data_offset(self, stream) -> int:
        stream.seek(0)
        for _ in range(self._data_first_line - 1):
            stream.readline()
        return stream.tell()

    def _time_at(self, stream, offset: int, data_offset: int) -> tuple[int, float] | None:
        """(offset of the first line starting at or after ``offset``, its time), None if unknown."""
        stream.seek(offset)
        data = stream.read(8192)
        if offset > data_offset:
            newline = data.find(b"\n")
            if newline < 0:
                return None
            line_start, data = offset + newline + 1, data[newline + 1 :]
        else:
            line_start = offset
        end = data.find(b"\n")
        if end < 0:
            return None
        cells = data[:end].split(b",")
        try:
            return line_start, float(cells[self._index[TIME_COLUMN]])
        except (ValueError, IndexError):
            return None

    def _seek_point(self, stream, start_s: float):
        """(byte offset, line number) of a line at or before the first sample ≥ start_s, by bisection."""
        if not isinstance(stream, io.BufferedReader):
            return None
        data_offset = self._data_offset(stream)
        lo, hi = data_offset, os.fstat(stream.fileno()).st_size
        while hi - lo > 65536:
            mid = (lo + hi) // 2
            probe = self._time_at(stream, mid, data_offset)
            if probe is None:
                return None  # a line we cannot read: fall back to reading from the start
            if probe[1] < start_s:
                lo = mid
            else:
                hi = mid
        found = self._time_at(stream, lo, data_offset)
        if found is None:
            return None
        offset = found[0]
        stream.seek(data_offset)
        newlines, position = 0, data_offset
        while position < offset:  # line numbers stay exact for error messages
            block = stream.read(min(1 << 20, offset - position))
            if not block:
                return None
            newlines += block.count(b"\n")
            position += len(block)
        return offset, self._data_first_line + newlines

    def end_time_s(self) -> float | None:
        """Time of the last complete line of a plain (not gzip) file, read from its tail."""
        try:
            with open(self.path, "rb") as raw:
                if raw.read(2) == b"\x1f\x8b":
                    return None
                size = raw.seek(0, os.SEEK_END)
                raw.seek(max(0, size - 65536))
                tail = raw.read().split(b"\n")
        except OSError:
            return None
        for line in reversed(tail[1:] if len(tail) > 1 else tail):
            cells = line.decode("utf-8", errors="replace").split(",")
            if len(cells) == len(self.columns):
                try:
                    return float(cells[self._index[TIME_COLUMN]])
                except ValueError:
                    continue
        return None

    def _to_block(self, rows, previous_time) -> SampleBlock:
        values, lines = rows.values, rows.line_numbers
        # Copies, not views: a view of one column would keep the whole parsed chunk (every
        # column) alive as long as the block, doubling a loaded log's memory.
        time_s = check_time(
            self.path, values[:, self._index[TIME_COLUMN]].copy(), lines, previous_time, TIME_COLUMN
        )
        flags = rows.texts.get(self._flags_index) if self._flags_index is not None else None
        n = len(time_s)
        fields = {"time_s": time_s}
        infinite = 0
        for sensor, name in SENSOR_FIELDS.items():
            if sensor not in self._sensor_index:
                continue  # missing group: SampleBlock fills NaN + invalid
            group = values[:, self._sensor_index[sensor]]
            inf = np.isinf(group)
            if inf.any():
                infinite += int(inf.sum())
                group = np.where(inf, np.nan, group)
            valid = np.all(np.isfinite(group), axis=1)
            if flags is not None:
                letter = FLAG_LETTERS[sensor]
                valid &= np.array([letter not in f for f in flags], dtype=bool)
            fields[name] = group
            fields[f"{sensor}_valid"] = valid
        for name, idx in self._truth_index.items():
            truth = values[:, idx]
            inf = np.isinf(truth)
            if inf.any():
                infinite += int(inf.sum())
                truth = np.where(inf, np.nan, truth)
            fields[name] = truth[:, 0] > 0.5 if name == "moving" else truth
        if infinite:
            self.warn(
                f"{self.path}: infinite values treated as missing ({infinite} in lines "
                f"{int(lines[0])}–{int(lines[-1])})"
            )
        fields["extra"] = {c: values[:, j].copy() for c, j in self._extra_index.items()}
        return SampleBlock(**fields) if n else SampleBlock.empty()


def looks_like_csv_v1(head_text: str) -> bool:
    """True when the text starts like a CSV v1 log (magic line, or a time_s column header)."""
    for line in head_text.lstrip("\ufeff").splitlines():
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            if _MAGIC_RE.match(stripped):
                return True
            continue
        return TIME_COLUMN in [c.strip() for c in stripped.split(",")]
    return False
