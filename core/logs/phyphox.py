"""Import of phyphox exports (the RWTH Aachen phone app): CSV, one file per sensor.

An experiment's CSV export is a zip (or its folder) with one table per sensor — ``Raw Data.csv``
for a one-sensor experiment, ``Accelerometer.csv``, ``Gyroscope.csv``, ``Magnetometer.csv``… for
several — and a ``meta/`` folder. Each table: a quoted header, ``"Time (s)"`` (seconds since
the experiment started) then the axes, for example ``"Gyroscope x (rad/s)"``,
``"Acceleration x (m/s^2)"`` or ``"Linear Acceleration x (m/s^2)"``, ``"Magnetic field x (µT)"``;
the ``Absolute …`` columns are left out. Delimiter comma, semicolon (with decimal commas) or tab.

Columns are told by sensor word and unit, never by the file's name. Whether the accelerometer
includes gravity ("Acceleration with g" against "Linear Acceleration", whose column names can be
the same) is told from the data by ``imuscope.core.logs.checks`` (the norm at rest), and a "Linear"
column is named gravity-removed in the header.
"""

from __future__ import annotations

import os
import re

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.exportfiles import ExportFiles
from imuscope.core.logs.merge import merged_block
from imuscope.core.logs.tables import parse_table, read_text, sniff_delimiter, split_header

_AXIS = re.compile(r"^(?P<what>.*?)\s*(?P<axis>[xyzXYZ])\s*\((?P<unit>[^)]*)\)$")
_SENSOR_WORDS = (("gyro", "gyro"), ("magnetic", "mag"), ("acceleration", "acc"))
_UNITS = {
    "gyro": {"rad/s": "rad/s", "deg/s": "deg/s", "°/s": "deg/s"},
    "acc": {"m/s^2": "m/s2", "m/s²": "m/s2", "m/s2": "m/s2", "g": "g"},
    "mag": {"µt": "uT", "μt": "uT", "ut": "uT", "mt": "mT"},
}


def _sensor_columns(columns) -> dict:
    """sensor → ([x, y, z] column indices, unit, label) of a phyphox header."""
    found: dict = {}
    for j, name in enumerate(columns):
        match = _AXIS.match(name)
        if not match:
            continue
        what = match.group("what").lower()
        sensor = next((s for word, s in _SENSOR_WORDS if word in what), None)
        if sensor is None:
            continue
        unit = _UNITS[sensor].get(match.group("unit").strip().lower().replace(" ", ""))
        found.setdefault(sensor, {"axes": {}, "unit": unit, "label": match.group("what").strip()})
        found[sensor]["axes"][match.group("axis").lower()] = j
    return {s: v for s, v in found.items() if set(v["axes"]) == {"x", "y", "z"}}


def looks_like_phyphox(head_text: str) -> bool:
    first = head_text.lstrip("\ufeff").split("\n", 1)[0]
    columns = split_header(first, sniff_delimiter(first))
    return (
        bool(columns)
        and columns[0] == "Time (s)"
        and '"' in first
        and bool(_sensor_columns(columns))
    )


def phyphox_tables(files: ExportFiles) -> list[str]:
    return [
        n
        for n in files.names
        if n.lower().endswith(".csv")
        and not n.startswith("meta/")
        and "/meta/" not in n
        and looks_like_phyphox(files.head_text(n, 1024))
    ]


def read_phyphox(path, files: ExportFiles | None = None) -> ArrayLogReader:
    """A phyphox table (``path`` a CSV) or export (``files`` its folder or zip)."""
    path = os.fspath(path)
    if files is None:
        sources = [(path, read_text(path))]
    else:
        sources = [(files.where(n), files.read_text(n)) for n in phyphox_tables(files)]
    streams: dict = {}
    labels = {}
    for where, text in sources:
        table = parse_table(text, where)
        for sensor, found in _sensor_columns(table.columns).items():
            if sensor in streams:
                continue  # the first table holding a sensor is used
            if found["unit"] is None:
                raise LogFormatError(
                    where, f"unknown unit in {table.columns[found['axes']['x']]!r}", line=1
                )
            values = table.values[:, [found["axes"][a] for a in "xyz"]]
            if found["unit"] == "mT":
                values, found["unit"] = values * 1e3, "uT"
            streams[sensor] = (table.values[:, 0], values, found["unit"])
            labels[sensor] = f"{found['label']} ({os.path.basename(where.split('!')[-1])})"
    if "gyro" not in streams:
        if files is None and streams:
            raise LogFormatError(
                path,
                "a phyphox table without a gyroscope: export the gyroscope with it "
                "(a folder or zip of the experiment's tables is read as one recording)",
            )
        raise LogFormatError(path, "phyphox export without a gyroscope table")
    gyro_t, gyro_v, gyro_unit = streams["gyro"]
    acc = streams.get("acc")
    mag = streams.get("mag")
    block = merged_block(
        (gyro_t, gyro_v),
        acc=acc[:2] if acc else None,
        mag=mag[:2] if mag else None,
        acc_units=acc[2] if acc else "m/s2",
        gyro_units=gyro_unit,
    )
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "phyphox export",
        "columns_used": labels,
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
    }
    if acc and "linear" in labels["acc"].lower():
        header["acc_gravity_removed"] = True
    return ArrayLogReader(path, block, header, "phyphox")
