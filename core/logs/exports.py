"""Multi-file exports — a folder, or a zip of one — recognised as ONE recording.

=============== ===================================================== =========================
format          recognised by                                         module
=============== ===================================================== =========================
asl             ``mav0/imu0/data.csv`` (EuRoC, TUM-VI)                :mod:`imuscope.core.logs.asl`
rosbag          ``metadata.yaml`` beside a ``.db3``/``.mcap`` (ROS 2) :mod:`imuscope.core.logs.rosbag`
sensor-logger   ``Gyroscope.csv`` with ``time,seconds_elapsed,…``     :mod:`imuscope.core.logs.sensorlogger`
ximu3-export    ``Inertial.csv`` (x-IMU3 GUI), in the folder or a      :mod:`imuscope.core.logs.ximu`
                device subfolder
ngimu-export    ``sensors.csv`` + ``quaternion.csv`` (NGIMU, x-IMU)   :mod:`imuscope.core.logs.ximu`
phyphox         tables whose header is ``"Time (s)","Gyroscope x …``  :mod:`imuscope.core.logs.phyphox`
=============== ===================================================== =========================

Files are told by their *content* (the header line), names only say where to look. A zip may
hold the export under one top folder. :func:`export_kind` is cheap (a few header lines read).
"""

from __future__ import annotations

import os

from imuscope.core.logs.exportfiles import ExportFiles

EXPORT_FORMATS = ("asl", "rosbag", "sensor-logger", "ximu3-export", "ngimu-export", "phyphox")


def _top(files: ExportFiles) -> str:
    """The one top folder every member of a zip sits in (``"name/"``), else ``""``."""
    if not files.is_zip or not files.names:
        return ""
    tops = {n.split("/", 1)[0] for n in files.names}
    return next(iter(tops)) + "/" if len(tops) == 1 and all("/" in n for n in files.names) else ""


def export_kind(files: ExportFiles) -> str | None:
    """The export format of the folder or zip ``files``, or None."""
    from imuscope.core.logs.asl import looks_like_asl_imu
    from imuscope.core.logs.phyphox import looks_like_phyphox
    from imuscope.core.logs.sensorlogger import looks_like_sensor_logger
    from imuscope.core.logs.ximu import find_main

    top = _top(files)
    here = [n[len(top) :] for n in files.names if n.startswith(top)]
    shallow = [n for n in here if "/" not in n]
    for candidate in ("mav0/imu0/data.csv", "imu0/data.csv"):
        if candidate in here and looks_like_asl_imu(files.head_text(top + candidate, 1024)):
            return "asl"
    if (
        not files.is_zip
        and "metadata.yaml" in shallow
        and any(n.endswith((".db3", ".mcap")) for n in shallow)
    ):
        return "rosbag"
    for name in ("Gyroscope.csv", "GyroscopeUncalibrated.csv"):
        if name in shallow and looks_like_sensor_logger(files.head_text(top + name, 512)):
            return "sensor-logger"
    main = find_main(files)
    if main and main[1][len(top) :].count("/") <= 1:
        devices = {
            n.rsplit("/", 1)[0]
            for n in files.find(main[1].rsplit("/", 1)[-1])
            if n[len(top) :].count("/") == 1
        }
        if (
            main[1][len(top) :].count("/") == 0 or len(devices) == 1
        ):  # several devices: each is a recording
            return "ximu3-export" if main[0] == "x-imu3" else "ngimu-export"
    if any(
        n.lower().endswith(".csv") and looks_like_phyphox(files.head_text(top + n, 1024))
        for n in shallow
    ):
        return "phyphox"
    return None


def read_export(path, files: ExportFiles, kind: str):
    """The reader of the export ``files`` (at ``path``) of format ``kind``."""
    if kind == "asl":
        from imuscope.core.logs.asl import read_asl

        return read_asl(path, files)
    if kind == "rosbag":
        from imuscope.core.logs.rosbag import read_rosbag

        return read_rosbag(path)
    if kind == "sensor-logger":
        from imuscope.core.logs.sensorlogger import read_sensor_logger

        return read_sensor_logger(path, files)
    if kind in ("ximu3-export", "ngimu-export"):
        from imuscope.core.logs.ximu import read_ximu_export

        return read_ximu_export(path, files)
    from imuscope.core.logs.phyphox import read_phyphox

    return read_phyphox(path, files)


def folder_is_export(folder) -> bool:
    """Whether a folder is itself one recording (cheap: a listing and a few header lines)."""
    try:
        names = set(os.listdir(folder))
    except OSError:
        return False
    hints = {
        "mav0",
        "imu0",
        "metadata.yaml",
        "Gyroscope.csv",
        "GyroscopeUncalibrated.csv",
        "Inertial.csv",
        "sensors.csv",
    }
    csvs = [n for n in names if n.lower().endswith(".csv")]
    subfolder_main = any(
        os.path.isfile(os.path.join(folder, d, "Inertial.csv"))
        for d in names
        if os.path.isdir(os.path.join(folder, d))
    )
    if not (names & hints or subfolder_main or csvs):
        return False
    return export_kind(ExportFiles(folder)) is not None
