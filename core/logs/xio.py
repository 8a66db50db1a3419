"""Import of the x-io / x-IMU3 CSV style: ``Time (s),Gyroscope X (deg/s),…,Magnetometer X (uT)``.

Columns are recognised by their header text "Sensor Axis (unit)", in any order; a group is
present when all three axes are. Units are converted to the 1056's (g, °/s, gauss):

- gyroscope: deg/s (also dps, rad/s)
- accelerometer: g (also m/s^2)
- magnetometer: uT / µT (→ gauss ÷ 100), also a.u. (taken as µT: x-IMU3 calibrated output),
  G / gauss, mG
- time: ``Time (s)`` or ``Timestamp (us)`` (x-IMU3 GUI exports)

Other columns are kept in ``block.extra`` under their header text. Time may repeat (zero Δt,
as in the x-io gait recording) but may not go backwards. The file streams like CSV v1.
"""

from __future__ import annotations

import re
from typing import Iterator

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import BaseLogReader
from imuscope.core.logs.csvparse import RowParser, check_time, stream_blocks
from imuscope.core.logs.textio import LineSource, open_bytes
from imuscope.core.samples import GRAVITY_MPS2, MICROTESLA_PER_GAUSS, SampleBlock

_COLUMN_RE = re.compile(
    r"^\s*(?P<sensor>[A-Za-z ]+?)\s+(?P<axis>[XYZxyz])\s*\((?P<unit>[^)]*)\)\s*$"
)
_TIME_COLUMNS = {"time (s)": 1.0, "timestamp (us)": 1e-6, "timestamp (µs)": 1e-6, "time (ms)": 1e-3}

_SENSORS = {"gyroscope": "gyro", "accelerometer": "acc", "magnetometer": "mag"}
# unit text (lower case, spaces removed) → factor to the 1056's unit, per sensor
_UNIT_FACTORS = {
    "gyro": {"deg/s": 1.0, "dps": 1.0, "°/s": 1.0, "rad/s": float(np.degrees(1.0))},
    "acc": {
        "g": 1.0,
        "m/s^2": 1.0 / GRAVITY_MPS2,
        "m/s2": 1.0 / GRAVITY_MPS2,
        "m/s²": 1.0 / GRAVITY_MPS2,
    },
    "mag": {
        "ut": 1.0 / MICROTESLA_PER_GAUSS,
        "µt": 1.0 / MICROTESLA_PER_GAUSS,
        "a.u.": 1.0 / MICROTESLA_PER_GAUSS,
        "g": 1.0,
        "gauss": 1.0,
        "mg": 1e-3,
    },
}
_FIELDS = {"acc": "acc_g", "gyro": "gyro_dps", "mag": "mag_gauss"}


def _split_header(line: str) -> list[str]:
    return [cell.strip() for cell in line.lstrip("\ufeff").split(",")]


def _time_column(columns) -> int | None:
    for j, name in enumerate(columns):
        if name.lower() in _TIME_COLUMNS:
            return j
    return None


def looks_like_xio(head_text: str) -> bool:
    """True when the first non-empty line is an x-io style header (a time and a sensor column)."""
    first = next((line for line in head_text.lstrip("\ufeff").splitlines() if line.strip()), "")
    columns = _split_header(first)
    if _time_column(columns) is None:
        return False
    return any(
        (m := _COLUMN_RE.match(c)) and m.group("sensor").strip().lower() in _SENSORS
        for c in columns
    )


class XioCsvReader(BaseLogReader):
    """Stream an x-io style CSV, converting to g, °/s and gauss."""

    format = "xio-csv"

    def __init__(self, path):
        super().__init__(path)
        stream = open_bytes(self.path)
        try:
            source = LineSource(stream, self.path)
            while True:
                item = source.readline()
                if item is None:
                    raise LogFormatError(self.path, "empty file")
                if item[0].strip():
                    break
            self._header_line = source.next_line - 1
            self.columns = _split_header(item[0])
        finally:
            stream.close()
        self._time_index = _time_column(self.columns)
        if self._time_index is None:
            raise LogFormatError(
                self.path, "no 'Time (s)' column in the x-io header", line=self._header_line
            )
        self._time_factor = _TIME_COLUMNS[self.columns[self._time_index].lower()]
        axes: dict[str, dict[str, tuple[int, float]]] = {}
        used = {self._time_index}
        for j, name in enumerate(self.columns):
            match = _COLUMN_RE.match(name)
            if not match:
                continue
            sensor = _SENSORS.get(match.group("sensor").strip().lower())
            if sensor is None:
                continue
            unit = match.group("unit").strip().lower().replace(" ", "")
            factor = _UNIT_FACTORS[sensor].get(unit)
            if factor is None:
                raise LogFormatError(
                    self.path,
                    f"unknown unit {match.group('unit')!r} for {match.group('sensor')}",
                    line=self._header_line,
                    column=name,
                )
            axis = match.group("axis").upper()
            if axis in axes.setdefault(sensor, {}):
                raise LogFormatError(
                    self.path,
                    f"{match.group('sensor')} {axis} appears twice",
                    line=self._header_line,
                    column=name,
                )
            axes[sensor][axis] = (j, factor)
        self._groups = {}
        for sensor, found in axes.items():
            if set(found) != {"X", "Y", "Z"}:
                missing = ", ".join(sorted({"X", "Y", "Z"} - set(found)))
                raise LogFormatError(
                    self.path, f"{sensor} group lacks axis {missing}", line=self._header_line
                )
            self._groups[sensor] = (
                [found[a][0] for a in "XYZ"],
                np.array([found[a][1] for a in "XYZ"]),
            )
            used.update(found[a][0] for a in "XYZ")
        self._extra_index = {
            name: j for j, name in enumerate(self.columns) if j not in used and name
        }
        self.header = {
            "source_format": "x-io CSV",
            "columns": self.columns,
            "sensors": sorted(self._groups),
        }

    def _to_block(self, rows, previous_time) -> SampleBlock:
        values = rows.values
        time_s = check_time(
            self.path,
            values[:, self._time_index] * self._time_factor,
            rows.line_numbers,
            previous_time,
            self.columns[self._time_index],
        )
        fields = {"time_s": time_s}
        for sensor, (index, factor) in self._groups.items():
            group = values[:, index] * factor
            group[np.isinf(group)] = np.nan
            fields[_FIELDS[sensor]] = group
        fields["extra"] = {
            name: values[:, j].copy() for name, j in self._extra_index.items()
        }  # not views: see csv_v1
        return SampleBlock(**fields)

    def _iter_chunks(
        self, chunk_samples: int, start_s: float | None = None
    ) -> Iterator[SampleBlock]:
        stream = open_bytes(self.path)
        try:
            source = LineSource(stream, self.path)
            source.skip(self._header_line)
            unnamed = [j for j, name in enumerate(self.columns) if not name]
            parser = RowParser(
                self.path,
                self.columns,
                text_columns=unnamed,
                lenient_columns=self._extra_index.values(),
                warn=self.warn,
            )
            yield from stream_blocks(source, parser, self._to_block, chunk_samples)
            if getattr(stream, "truncated", False):
                self.warn(
                    f"{self.path}: gzip stream ends without its end marker; read up to the last complete line"
                )
        finally:
            stream.close()
