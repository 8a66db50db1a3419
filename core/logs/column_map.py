"""A column mapping: how to read a CSV no reader recognises, as a small strict JSON file.

``imuscope info|process|convert|score FILE --map MAP.json`` (and for a folder: each CSV the map
fits). The keys, all checked (an unknown key, a wrong type or unit is an error naming the map):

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

from core.errors import LogFormatError
from core.logs.base import ArrayLogReader
from core.logs.merge import merged_block
from core.logs.tables import parse_table

FORMAT_NAME = "imuscope-column-map"
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}
SENSOR_UNITS = {"gyro": {"rad/s": ("rad/s", 1.0), "deg/s": ("deg/s", 1.0)},
                "acc": {"m/s2": ("m/s2", 1.0), "m/s^2": ("m/s2", 1.0), "g": ("g", 1.0)},
                "mag": {"uT": ("uT", 1.0), "µT": ("uT", 1.0), "nT": ("uT", 1e-3), "gauss": ("gauss", 1.0),
                        "G": ("gauss", 1.0), "mG": ("gauss", 1e-3)}}
POS_UNITS = {"m": 1.0, "mm": 1e-3}
TOP_KEYS = {"format", "version", "delimiter", "header_rows", "comment", "time", "gyro", "acc", "mag", "reference"}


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


def _column_list(path, where: str, value, count: int) -> list:
    if not isinstance(value, list) or len(value) != count or not all(
            (isinstance(v, str) and v) or (isinstance(v, int) and not isinstance(v, bool) and v >= 1) for v in value):
        raise _bad(path, f"{where} must be a list of {count} column names or numbers from 1")
    return value


def _keys(path, where: str, record, allowed: set, required: set = frozenset()):
    if not isinstance(record, dict):
        raise _bad(path, f"{where} must be an object")
    unknown = sorted(set(record) - allowed)
    if unknown:
        raise _bad(path, f"unknown key {unknown[0]!r} in {where} (allowed: {', '.join(sorted(allowed))})")
    missing = sorted(required - set(record))
    if missing:
        raise _bad(path, f"{where} needs {missing[0]!r}")


def parse_column_map(record, path="MAP.json") -> ColumnMap:
    """A validated ColumnMap from the JSON object ``record``. Raises LogFormatError naming ``path``."""
    path = os.fspath(path)
    _keys(path, "the map", record, TOP_KEYS, {"format", "version", "gyro"})
    if record["format"] != FORMAT_NAME or record["version"] != 1:
        raise _bad(path, f"'format' must be {FORMAT_NAME!r} and 'version' 1")
    cmap = ColumnMap(path)
    delimiter = record.get("delimiter")
    if delimiter is not None and delimiter not in (",", ";", "\t", " "):
        raise _bad(path, "'delimiter' must be ',', ';', a tab or a space")
    cmap.delimiter = delimiter
    header_rows = record.get("header_rows", 1)
    if not isinstance(header_rows, int) or isinstance(header_rows, bool) or not 0 <= header_rows <= 20:
        raise _bad(path, "'header_rows' must be a whole number from 0 to 20")
    cmap.header_rows = header_rows
    comment = record.get("comment")
    if comment is not None and (not isinstance(comment, str) or not comment):
        raise _bad(path, "'comment' must be a non-empty text")
    cmap.comment = comment
    time = record.get("time")
    if time is None:
        raise _bad(path, "needs 'time' (a column and its unit, or rate_hz)")
    _keys(path, "'time'", time, {"column", "unit", "rate_hz"})
    if "rate_hz" in time:
        rate = time["rate_hz"]
        if set(time) != {"rate_hz"} or not isinstance(rate, (int, float)) or isinstance(rate, bool) or not 0.01 <= rate <= 1e5:
            raise _bad(path, "'time' with 'rate_hz' takes only a rate from 0.01 to 100000 Hz")
        cmap.rate_hz = float(rate)
    else:
        _keys(path, "'time'", time, {"column", "unit"}, {"column", "unit"})
        cmap.time_column = _column_list(path, "'time' column", [time["column"]], 1)[0]
        if time["unit"] not in TIME_UNITS:
            raise _bad(path, f"'time' unit {time['unit']!r} is none of {', '.join(TIME_UNITS)}")
        cmap.time_factor = TIME_UNITS[time["unit"]]
    for sensor in ("gyro", "acc", "mag"):
        if sensor not in record:
            continue
        spec = record[sensor]
        _keys(path, f"'{sensor}'", spec, {"columns", "unit", "signs"}, {"columns", "unit"})
        columns = _column_list(path, f"'{sensor}' columns", spec["columns"], 3)
        if spec["unit"] not in SENSOR_UNITS[sensor]:
            raise _bad(path, f"'{sensor}' unit {spec['unit']!r} is none of {', '.join(SENSOR_UNITS[sensor])}")
        signs = spec.get("signs", [1, 1, 1])
        if not (isinstance(signs, list) and len(signs) == 3 and all(s in (1, -1) and not isinstance(s, bool) for s in signs)):
            raise _bad(path, f"'{sensor}' signs must be three of 1 or -1")
        unit, factor = SENSOR_UNITS[sensor][spec["unit"]]
        cmap.sensors[sensor] = SensorColumns(columns, unit, factor, np.array(signs, float))
    if "reference" in record:
        ref = record["reference"]
        _keys(path, "'reference'", ref, {"quat", "pos", "pos_unit", "frame"}, {"quat"})
        if ref.get("frame", "other") not in ("other", "enu"):
            raise _bad(path, "'reference' frame must be 'enu' (already sensor→ENU) or 'other' (motion capture: aligned when scored)")
        cmap.reference_frame = ref.get("frame", "other")
        cmap.quat = _column_list(path, "'reference' quat", ref["quat"], 4)
        if "pos" in ref:
            cmap.pos = _column_list(path, "'reference' pos", ref["pos"], 3)
        unit = ref.get("pos_unit", "m")
        if unit not in POS_UNITS:
            raise _bad(path, f"'reference' pos_unit {unit!r} is none of {', '.join(POS_UNITS)}")
        cmap.pos_factor = POS_UNITS[unit]
    return cmap


def load_column_map(path) -> ColumnMap:
    from core.jsonio import load_json_file

    return parse_column_map(load_json_file(path), path)


def read_header_columns(path, cmap: ColumnMap) -> list | None:
    """The column names of ``path`` as the map reads them (None when unreadable)."""
    from core.logs.textio import read_head

    try:
        text = read_head(path, 65536).decode("utf-8", errors="replace")
    except LogFormatError:
        return None
    try:
        table = parse_table(_only_head(text, cmap), os.fspath(path), header_rows_of(cmap), cmap.delimiter, cmap.comment,
                            names_line=1)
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
    from core.logs.tables import read_text

    path = os.fspath(path)
    text = read_text(path) if text is None else text
    if cmap.header_rows == 0:  # no header: number the columns
        first = next((line for line in text.splitlines() if line.strip() and not (cmap.comment and line.startswith(cmap.comment))), "")
        from core.logs.tables import sniff_delimiter

        delimiter = cmap.delimiter or sniff_delimiter(first)
        text = delimiter.join(str(j + 1) for j in range(len(first.split(delimiter)))) + "\n" + text
    table = parse_table(text, path, header_rows_of(cmap), cmap.delimiter, cmap.comment, names_line=1)
    missing = [name for name in cmap.wanted_columns() if _index(table.columns, name) is None]
    if missing:
        shown = ", ".join(table.columns[:12])
        raise LogFormatError(path, f"column {missing[0]!r} of the map {cmap.path} is not in the file (its columns: {shown})",
                             line=table.first_line - 1)

    def columns(names):
        return table.values[:, [_index(table.columns, n) for n in names]]

    n = len(table.values)
    time_s = (np.arange(n) / cmap.rate_hz if cmap.rate_hz else columns([cmap.time_column])[:, 0] * cmap.time_factor)
    streams = {sensor: (time_s, columns(spec.columns) * spec.factor * spec.signs) for sensor, spec in cmap.sensors.items()}
    truth = {}
    if cmap.quat:
        truth["true_quat"] = (time_s, columns(cmap.quat))
        if cmap.pos:
            truth["true_pos_m"] = (time_s, columns(cmap.pos) * cmap.pos_factor)
    block = merged_block(streams["gyro"], acc=streams.get("acc"), mag=streams.get("mag"), **truth,
                         acc_units=cmap.sensors["acc"].unit if "acc" in cmap.sensors else "m/s2",
                         gyro_units=cmap.sensors["gyro"].unit,
                         mag_units=cmap.sensors["mag"].unit if "mag" in cmap.sensors else "uT")
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {"source_format": "CSV read with a column map", "column_map": cmap.path,
              "sample_interval_ms": interval_ms, "data_interval_ms": interval_ms,
              "has_truth": "true_quat" in truth}
    if truth:
        header["reference_frame"] = cmap.reference_frame
    return ArrayLogReader(path, block, header, "mapped-csv")
