"""A column mapping: how to read a CSV no reader recognises, as a small strict JSON file.

``imuscope info|process|convert|score FILE --map MAP.json`` (and for a folder: each CSV the map
fits); the window's import dialog (``imuscope.app.gui.import_dialog``) writes the same JSON. The keys,
all checked against ``imuscope.core.files.schema.column_map_schema`` (an unknown key, a wrong type or unit is an
error naming the map and the key):

.. code-block:: json

    {"format": "imuscope-column-map", "version": 1,
     "delimiter": ",", "header_rows": 1, "comment": "#",
     "time": {"column": "timestamp", "unit": "ms"},
     "gyro": {"columns": ["gx", "gy", "gz"], "unit": "rad/s", "signs": [1, 1, 1]},
     "acc":  {"columns": ["ax", "ay", "az"], "unit": "m/s2"},
     "mag":  {"columns": ["mx", "my", "mz"], "unit": "uT"},
     "reference": {"quat": ["qw", "qx", "qy", "qz"], "pos": ["px", "py", "pz"], "pos_unit": "m"}}

- ``delimiter``: ``,`` ``;`` tab or space (default: told from the header line); ``header_rows``:
  lines of header, the first naming the columns, the others (units, notes) skipped (default 1;
  0: no header, columns are numbers from 1); ``comment``: lines starting with it before the
  header are skipped.
- ``time``: ``column`` (a name, or a number from 1) with ``unit`` ``s``, ``ms``, ``us`` or ``ns``;
  or ``rate_hz`` for a file without a time column.
- ``gyro`` (required), ``acc``, ``mag``: ``columns`` in the sensor's x, y, z order (this is the
  axis order), ``unit`` (gyro ``rad/s`` ``deg/s``; acc ``m/s2`` ``g``; mag ``uT`` ``gauss`` ``mG``
  ``nT``), optional ``signs`` (±1 each: a flipped axis).
- ``reference``: ``quat`` (w, x, y, z columns: sensor→world), optional ``pos`` and ``pos_unit``
  (``m``, ``mm``), ``frame``: ``other`` (default: motion capture, its world and body rotations
  fitted when scored) or ``enu`` (already sensor→ENU, scored as it is).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.merge import merged_block
from imuscope.core.logs.tables import parse_table

FORMAT_NAME = "imuscope-column-map"
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}
SENSOR_UNITS = {
    "gyro": {"rad/s": ("rad/s", 1.0), "deg/s": ("deg/s", 1.0)},
    "acc": {"m/s2": ("m/s2", 1.0), "m/s^2": ("m/s2", 1.0), "g": ("g", 1.0)},
    "mag": {
        "uT": ("uT", 1.0),
        "µT": ("uT", 1.0),
        "nT": ("uT", 1e-3),
        "gauss": ("gauss", 1.0),
        "G": ("gauss", 1.0),
        "mG": ("gauss", 1e-3),
    },
}
POS_UNITS = {"m": 1.0, "mm": 1e-3}


@dataclass
class SensorColumns:
    columns: list
    unit: str  # as merged_block takes it
    factor: float
    signs: np.ndarray


@dataclass
class ColumnMap:
    path: str
    time_column: object = None
    time_factor: float = 1.0
    rate_hz: float | None = None
    sensors: dict = field(default_factory=dict)
    quat: list | None = None
    pos: list | None = None
    pos_factor: float = 1.0
    delimiter: str | None = None
    header_rows: int = 1
    comment: str | None = None
    reference_frame: str = "other"

    def wanted_columns(self) -> list:
        names = [] if self.time_column is None else [self.time_column]
        for sensor in self.sensors.values():
            names += sensor.columns
        return names + (self.quat or []) + (self.pos or [])

    def fits(self, columns: list) -> bool:
        """Whether a table with header ``columns`` has every column the map names."""
        return all(_index(columns, name) is not None for name in self.wanted_columns())


def _index(columns: list, name) -> int | None:
    if isinstance(name, int):
        return name - 1 if 1 <= name <= len(columns) else None
    return columns.index(name) if name in columns else None


def _bad(path, problem: str):
    return LogFormatError(path, f"column map: {problem}")


def parse_column_map(record, path="MAP.json") -> ColumnMap:
    """A validated ColumnMap from the JSON object ``record``: its shape by
    ``imuscope.core.files.schema.column_map_schema`` (strict: an unknown key is an error), then what one key
    implies for another. Raises LogFormatError naming ``path``."""
    from imuscope.core.files.schema import SchemaError, check, column_map_schema

    path = os.fspath(path)
    try:
        check(column_map_schema(), record)
    except SchemaError as exc:
        raise _bad(path, str(exc)) from None
    cmap = ColumnMap(path)
    cmap.delimiter = record.get("delimiter")
    cmap.header_rows = record.get("header_rows", 1)
    comment = record.get("comment")
    if comment is not None and not comment:
        raise _bad(path, "comment: must be a non-empty text")
    cmap.comment = comment
    time = record["time"]
    if "rate_hz" in time:
        if set(time) != {"rate_hz"}:
            raise _bad(
                path, "time: 'rate_hz' (a file without a time column) takes no 'column' or 'unit'"
            )
        cmap.rate_hz = float(time["rate_hz"])
    else:
        missing = sorted({"column", "unit"} - set(time))
        if missing:
            raise _bad(path, f"time: needs {missing[0]!r} (a column and its unit, or rate_hz)")
        cmap.time_column = time["column"]
        cmap.time_factor = TIME_UNITS[time["unit"]]
    for sensor in ("gyro", "acc", "mag"):
        if sensor in record:
            spec = record[sensor]
            unit, factor = SENSOR_UNITS[sensor][spec["unit"]]
            cmap.sensors[sensor] = SensorColumns(
                spec["columns"], unit, factor, np.array(spec.get("signs", [1, 1, 1]), float)
            )
    if "reference" in record:
        ref = record["reference"]
        cmap.reference_frame = ref.get("frame", "other")
        cmap.quat = ref["quat"]
        cmap.pos = ref.get("pos")
        cmap.pos_factor = POS_UNITS[ref.get("pos_unit", "m")]
    return cmap


def load_column_map(path) -> ColumnMap:
    from imuscope.core.files.jsonio import load_json_file

    return parse_column_map(load_json_file(path), path)


def read_header_columns(path, cmap: ColumnMap) -> list | None:
    """The column names of ``path`` as the map reads them (None when unreadable)."""
    from imuscope.core.logs.textio import read_head

    try:
        text = read_head(path, 65536).decode("utf-8", errors="replace")
    except LogFormatError:
        return None
    try:
        table = parse_table(
            _only_head(text, cmap),
            os.fspath(path),
            header_rows_of(cmap),
            cmap.delimiter,
            cmap.comment,
            names_line=1,
        )
    except LogFormatError:
        return None
    return table.columns


def header_rows_of(cmap: ColumnMap) -> int:
    return max(1, cmap.header_rows)


def _only_head(text: str, cmap: ColumnMap) -> str:
    lines = text.splitlines()
    return "\n".join(lines[: 50 + cmap.header_rows])


def header_line(text: str, cmap: ColumnMap) -> str | None:
    """The line of ``text`` that names the columns as ``cmap`` reads it (comment lines before it
    skipped), stripped; None for a map of a file without a header. What the window remembers a
    mapping by (files with the same header line get the same mapping)."""
    if cmap.header_rows == 0:
        return None
    for line in text.lstrip("\ufeff").splitlines():
        if not line.strip() or (cmap.comment and line.startswith(cmap.comment)):
            continue
        return line.strip()
    return None


def read_mapped(path, cmap: ColumnMap, text: str | None = None) -> ArrayLogReader:
    """The CSV at ``path`` read as ``cmap`` says (``text``: its content when already read, e.g.
    the first lines only, for a trial). Raises LogFormatError naming the file or the map."""
    from imuscope.core.logs.tables import read_text

    path = os.fspath(path)
    text = read_text(path) if text is None else text
    if cmap.header_rows == 0:  # no header: number the columns
        first = next(
            (
                line
                for line in text.splitlines()
                if line.strip() and not (cmap.comment and line.startswith(cmap.comment))
            ),
            "",
        )
        from imuscope.core.logs.tables import sniff_delimiter

        delimiter = cmap.delimiter or sniff_delimiter(first)
        text = delimiter.join(str(j + 1) for j in range(len(first.split(delimiter)))) + "\n" + text
    table = parse_table(
        text, path, header_rows_of(cmap), cmap.delimiter, cmap.comment, names_line=1
    )
    missing = [name for name in cmap.wanted_columns() if _index(table.columns, name) is None]
    if missing:
        shown = ", ".join(table.columns[:12])
        raise LogFormatError(
            path,
            f"column {missing[0]!r} of the map {cmap.path} is not in the file (its columns: {shown})",
            line=table.first_line - 1,
        )

    def columns(names):
        return table.values[:, [_index(table.columns, n) for n in names]]

    n = len(table.values)
    time_s = (
        np.arange(n) / cmap.rate_hz
        if cmap.rate_hz
        else columns([cmap.time_column])[:, 0] * cmap.time_factor
    )
    streams = {
        sensor: (time_s, columns(spec.columns) * spec.factor * spec.signs)
        for sensor, spec in cmap.sensors.items()
    }
    truth = {}
    if cmap.quat:
        truth["true_quat"] = (time_s, columns(cmap.quat))
        if cmap.pos:
            truth["true_pos_m"] = (time_s, columns(cmap.pos) * cmap.pos_factor)
    block = merged_block(
        streams["gyro"],
        acc=streams.get("acc"),
        mag=streams.get("mag"),
        **truth,
        acc_units=cmap.sensors["acc"].unit if "acc" in cmap.sensors else "m/s2",
        gyro_units=cmap.sensors["gyro"].unit,
        mag_units=cmap.sensors["mag"].unit if "mag" in cmap.sensors else "uT",
    )
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "CSV read with a column map",
        "column_map": cmap.path,
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
        "has_truth": "true_quat" in truth,
    }
    if truth:
        header["reference_frame"] = cmap.reference_frame
    return ArrayLogReader(path, block, header, "mapped-csv")
