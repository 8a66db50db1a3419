"""Import of Sensor Logger exports (the iOS and Android app by Kelvin Choi): a folder, or its zip.

Each sensor is its own CSV, header ``time,seconds_elapsed,z,y,x`` (``time`` in ns since the
epoch; the axes written z, y, x: they are taken by name). Units and frames, from the app's own
reference (awesome-sensor-logger, UNITS.md and COORDINATES.md):

- ``Gyroscope.csv`` / ``GyroscopeUncalibrated.csv``: rad/s.
- ``Accelerometer.csv``: m/s², acceleration **without gravity** (user-induced motion only, on
  both platforms). ``TotalAcceleration.csv`` (Android): m/s² *with* gravity, the raw reading.
  ``Gravity.csv``: m/s². ``AccelerometerUncalibrated.csv``: with gravity, in g on iOS (m/s² when
  "Standardise Units & Frames" is on) and m/s² on Android: told apart here by its norm.
- ``Magnetometer.csv`` / ``MagnetometerUncalibrated.csv``: µT.
- ``Orientation.csv``: the phone's own fused attitude ``qz,qy,qx,qw`` (kept as extra columns
  ``device_q*``: it is the phone's estimate, not a reference).
- iOS writes accelerations with the opposite sign to Android (inertial rather than applied
  force) unless "Standardise Units & Frames" is on; the export's ``Metadata.csv`` names the
  platform. imuscope's convention is Android's (+1 g up at rest), so iOS values are negated.

The accelerometer used: TotalAcceleration, else the uncalibrated one, else Accelerometer +
Gravity; Accelerometer alone is gravity-removed and is named as such (``acc_gravity_removed`` in
the header): processing needs the reading with gravity. Calibrated gyroscope and magnetometer
are preferred over the uncalibrated ones.
"""

from __future__ import annotations

import os

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.exportfiles import ExportFiles
from imuscope.core.logs.merge import merged_block, on_time_base
from imuscope.core.logs.tables import parse_table
from imuscope.core.samples import GRAVITY_MPS2

AXES_HEADER = ("time", "seconds_elapsed")
SENSOR_FILES = (
    "Gyroscope.csv",
    "GyroscopeUncalibrated.csv",
    "Accelerometer.csv",
    "TotalAcceleration.csv",
    "AccelerometerUncalibrated.csv",
    "Gravity.csv",
    "Magnetometer.csv",
    "MagnetometerUncalibrated.csv",
    "Orientation.csv",
)


def looks_like_sensor_logger(head_text: str) -> bool:
    """A Sensor Logger CSV: ``time,seconds_elapsed,`` then axis columns."""
    first = [c.strip().strip('"') for c in head_text.lstrip("\ufeff").split("\n", 1)[0].split(",")]
    return first[:2] == list(AXES_HEADER) and (
        {"x", "y", "z"} <= set(first) or {"qx", "qw"} <= set(first)
    )


def is_sensor_logger_export(files: ExportFiles) -> bool:
    gyro = [
        n
        for n in files.names
        if n.rsplit("/", 1)[-1] in ("Gyroscope.csv", "GyroscopeUncalibrated.csv")
    ]
    return any(looks_like_sensor_logger(files.head_text(n, 512)) for n in gyro)


def _platform(files: ExportFiles, prefix: str) -> tuple[str | None, bool]:
    """(platform "ios"/"android"/None, standardised) from ``Metadata.csv`` when the export has one."""
    name = prefix + "Metadata.csv"
    if name not in files.names:
        return None, False
    lines = [line for line in files.read_text(name).splitlines() if line.strip()]
    if len(lines) < 2:
        return None, False
    keys = [c.strip().strip('"').lower() for c in lines[0].split(",")]
    values = [c.strip().strip('"').lower() for c in lines[1].split(",")]
    record = dict(zip(keys, values))
    platform = next((v for k, v in record.items() if k == "platform"), None)
    standardised = any(
        k.startswith("standardis") and v in ("true", "1", "yes") for k, v in record.items()
    )
    return (platform if platform in ("ios", "android") else None), standardised


def _vectors(files: ExportFiles, name: str, axes=("x", "y", "z")):
    """(time_s on the epoch clock, (n, len(axes)) values) of one sensor file."""
    where = files.where(name)
    table = parse_table(files.read_text(name), where)
    index = [table.index(a) for a in ("time", *axes)]
    if None in index:
        raise LogFormatError(
            where,
            f"Sensor Logger file lacks column(s) "
            f"{', '.join(a for a, j in zip(('time', *axes), index) if j is None)}",
            line=1,
        )
    return table.values[:, index[0]] * 1e-9, table.values[:, index[1:]]


def read_sensor_logger(path, files: ExportFiles) -> ArrayLogReader:
    gyro_names = [
        n
        for n in files.names
        if n.rsplit("/", 1)[-1] in ("Gyroscope.csv", "GyroscopeUncalibrated.csv")
    ]
    prefix = gyro_names[0][: -len(gyro_names[0].rsplit("/", 1)[-1])]
    present = {
        n[len(prefix) :]: n
        for n in files.names
        if n.startswith(prefix) and "/" not in n[len(prefix) :]
    }
    platform, standardised = _platform(files, prefix)
    sign = -1.0 if platform == "ios" and not standardised else 1.0
    used = {}
    gyro_file = "Gyroscope.csv" if "Gyroscope.csv" in present else "GyroscopeUncalibrated.csv"
    gyro = _vectors(files, present[gyro_file])
    used["gyroscope"] = gyro_file
    acc, acc_units, gravity_removed = None, "m/s2", False
    if "TotalAcceleration.csv" in present:
        acc = _vectors(files, present["TotalAcceleration.csv"])
        used["accelerometer"] = "TotalAcceleration.csv"
    elif "AccelerometerUncalibrated.csv" in present:
        t, values = _vectors(files, present["AccelerometerUncalibrated.csv"])
        norm = np.nanmedian(np.linalg.norm(values, axis=1)) if len(values) else np.nan
        acc_units = (
            "g" if norm < 0.5 * GRAVITY_MPS2 else "m/s2"
        )  # iOS writes g (≈1), Android m/s² (≈9.8)
        acc = (t, values)
        used["accelerometer"] = (
            f"AccelerometerUncalibrated.csv ({'g' if acc_units == 'g' else 'm/s²'}, told by its norm)"
        )
    elif "Accelerometer.csv" in present and "Gravity.csv" in present:
        t, user = _vectors(files, present["Accelerometer.csv"])
        gravity = on_time_base(t, *_vectors(files, present["Gravity.csv"]))
        acc = (t, user + gravity)
        used["accelerometer"] = "Accelerometer.csv + Gravity.csv"
    elif "Accelerometer.csv" in present:
        acc = _vectors(files, present["Accelerometer.csv"])
        gravity_removed = True
        used["accelerometer"] = "Accelerometer.csv (gravity removed by the phone)"
    if acc is not None:
        acc = (acc[0], sign * acc[1])
    mag_file = next(
        (f for f in ("Magnetometer.csv", "MagnetometerUncalibrated.csv") if f in present), None
    )
    mag = _vectors(files, present[mag_file]) if mag_file else None
    if mag_file:
        used["compass"] = mag_file
    extra = {}
    if "Orientation.csv" in present:
        t, q = _vectors(files, present["Orientation.csv"], axes=("qw", "qx", "qy", "qz"))
        extra = {f"device_q{axis}": (t, q[:, j]) for j, axis in enumerate("wxyz")}
        used["device orientation"] = "Orientation.csv (the phone's own estimate, extra columns)"
    block = merged_block(gyro, acc=acc, mag=mag, extra=extra, acc_units=acc_units)
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "Sensor Logger export",
        "platform": platform or "unknown (Metadata.csv absent)",
        "acceleration_sign": "negated (iOS convention → +1 g up)"
        if sign < 0
        else "as written (Android convention)",
        "files_used": used,
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
        "time_origin_s": float(np.nanmin(gyro[0])) if len(gyro[0]) else None,
    }
    if gravity_removed:
        header["acc_gravity_removed"] = True
    return ArrayLogReader(os.fspath(path), block, header, "sensor-logger")
