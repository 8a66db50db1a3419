"""Import of x-io's multi-file exports: the x-IMU3 GUI's folder and the NGIMU's (and x-IMU's)
``sensors.csv`` + ``quaternion.csv``.

- x-IMU3 GUI ("Data Logger" / export to CSV): a folder per device with ``Inertial.csv``
  (``Timestamp (us),Gyroscope X (deg/s)…,Accelerometer X (g)…``), ``Magnetometer.csv``
  (``Magnetometer X (a.u.)``: calibrated, in µT), ``Quaternion.csv`` (``Quaternion W``…),
  ``HighGAccelerometer.csv`` and others (temperature, battery, Euler angles…), each with its own
  time stamps.
- NGIMU: ``sensors.csv`` (``Time (s)``, gyroscope deg/s, accelerometer g, magnetometer µT,
  barometer hPa) and ``quaternion.csv`` (``Time (s),W,X,Y,Z``).

The gyroscope's file sets the time base; the magnetometer is interpolated onto it. The onboard
quaternion is the device's own AHRS estimate (its earth frame is x-io's, NWU by default), kept as
the extra columns ``onboard_qw``… — a peer to compare with, not a reference; so is the high-g
accelerometer (``high_g_acc_x_g``…). Column units as in ``imuscope.core.logs.xio``.
"""

from __future__ import annotations

import os

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.exportfiles import ExportFiles
from imuscope.core.logs.merge import merged_block
from imuscope.core.logs.tables import parse_table
from imuscope.core.logs.xio import _COLUMN_RE, _SENSORS, _TIME_COLUMNS, _UNIT_FACTORS

XIMU3_MAIN = "Inertial.csv"
NGIMU_MAIN = "sensors.csv"


def find_main(files: ExportFiles) -> tuple[str, str] | None:
    """(kind "x-imu3"/"ngimu", name of the gyroscope file) of an x-io export, or None."""
    for kind, basename in (("x-imu3", XIMU3_MAIN), ("ngimu", NGIMU_MAIN)):
        for name in files.find(basename):
            head = files.head_text(name, 1024).split("\n", 1)[0]
            if "Gyroscope X" in head and any(t in head.lower() for t in _TIME_COLUMNS):
                return kind, name
    return None


def _table_sensors(table, where):
    """(time_s, {sensor: (n, 3) in the 1056's units}) of an x-io style table."""
    lowered = [c.lower() for c in table.columns]
    time_index = next((j for j, c in enumerate(lowered) if c in _TIME_COLUMNS), None)
    if time_index is None:
        raise LogFormatError(where, "no time column ('Time (s)' or 'Timestamp (us)')", line=1)
    time_s = table.values[:, time_index] * _TIME_COLUMNS[lowered[time_index]]
    axes: dict = {}
    for j, name in enumerate(table.columns):
        match = _COLUMN_RE.match(name)
        sensor = _SENSORS.get(match.group("sensor").strip().lower()) if match else None
        if sensor is None:
            continue
        factor = _UNIT_FACTORS[sensor].get(match.group("unit").strip().lower().replace(" ", ""))
        if factor is None:
            raise LogFormatError(
                where, f"unknown unit {match.group('unit')!r}", line=1, column=name
            )
        axes.setdefault(sensor, {})[match.group("axis").upper()] = table.values[:, j] * factor
    return time_s, {
        s: np.column_stack([a[k] for k in "XYZ"])
        for s, a in axes.items()
        if set(a) == {"X", "Y", "Z"}
    }


def _quaternion(table, where):
    lowered = [c.lower() for c in table.columns]
    time_index = next((j for j, c in enumerate(lowered) if c in _TIME_COLUMNS), None)
    names = [
        next((j for j, c in enumerate(lowered) if c in (axis, f"quaternion {axis}")), None)
        for axis in "wxyz"
    ]
    if time_index is None or None in names:
        return None
    return table.values[:, time_index] * _TIME_COLUMNS[lowered[time_index]], table.values[:, names]


def read_ximu_export(path, files: ExportFiles) -> ArrayLogReader:
    kind, main = find_main(files)
    prefix = main[: -len(main.rsplit("/", 1)[-1])]
    siblings = {
        n[len(prefix) :].lower(): n
        for n in files.names
        if n.startswith(prefix) and "/" not in n[len(prefix) :]
    }
    time_s, sensors = _table_sensors(
        parse_table(files.read_text(main), files.where(main)), files.where(main)
    )
    if "gyro" not in sensors:
        raise LogFormatError(files.where(main), "no gyroscope columns", line=1)
    used = {"gyroscope": main}
    acc = (time_s, sensors["acc"]) if "acc" in sensors else None
    mag = (time_s, sensors["mag"]) if "mag" in sensors else None
    if mag is None and "magnetometer.csv" in siblings:
        name = siblings["magnetometer.csv"]
        mag_t, mag_sensors = _table_sensors(
            parse_table(files.read_text(name), files.where(name)), files.where(name)
        )
        if "mag" in mag_sensors:
            mag = (mag_t, mag_sensors["mag"])
            used["compass"] = name
    extra = {}
    quat_name = siblings.get("quaternion.csv")
    if quat_name:
        found = _quaternion(
            parse_table(files.read_text(quat_name), files.where(quat_name)), files.where(quat_name)
        )
        if found:
            extra.update(
                {f"onboard_q{axis}": (found[0], found[1][:, j]) for j, axis in enumerate("wxyz")}
            )
            used["onboard orientation"] = quat_name
    high_g = siblings.get("highgaccelerometer.csv")
    if high_g:
        hg_t, hg = _table_sensors(
            parse_table(files.read_text(high_g), files.where(high_g)), files.where(high_g)
        )
        if "acc" in hg:
            extra.update(
                {f"high_g_acc_{axis}_g": (hg_t, hg["acc"][:, j]) for j, axis in enumerate("xyz")}
            )
            used["high-g accelerometer"] = high_g
    block = merged_block(
        (time_s, sensors["gyro"]),
        acc=acc,
        mag=mag,
        extra=extra,
        acc_units="g",
        gyro_units="deg/s",
        mag_units="gauss",
    )
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "x-IMU3 GUI export" if kind == "x-imu3" else "NGIMU / x-IMU export",
        "files_used": used,
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
    }
    return ArrayLogReader(
        os.fspath(path), block, header, "ximu3-export" if kind == "x-imu3" else "ngimu-export"
    )
