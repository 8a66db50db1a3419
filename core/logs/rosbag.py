"""Import of ROS bags (ROS 1 ``.bag``; ROS 2 ``.db3`` or ``.mcap``, the file or its bag folder)
holding ``sensor_msgs/Imu`` and, optionally, ``sensor_msgs/MagneticField`` messages.

Read with the ``rosbags`` library (pure Python, no ROS install): ``pip install 'imuscope[ros]'``.
Units as ROS defines them (REP 103/145): angular velocity rad/s, linear acceleration m/s² with
gravity (specific force), magnetic field in tesla. Time: each message's ``header.stamp``, or the
bag's record time where the stamp is zero. With several IMU topics the busiest is read and the
others named in the header. The message's ``orientation`` (when its covariance does not say
"none", −1) is the driver's own estimate: kept as the extra columns ``onboard_qw``…
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.merge import merged_block

IMU_TYPE = "sensor_msgs/msg/Imu"
MAG_TYPE = "sensor_msgs/msg/MagneticField"
ROS1_MAGIC = b"#ROSBAG V2.0"
SQLITE_MAGIC = b"SQLite format 3\x00"
MCAP_MAGIC = b"\x89MCAP0\r\n"


def _stamp_s(message, recorded_ns: int) -> float:
    stamp = getattr(getattr(message, "header", None), "stamp", None)
    if stamp is not None:
        seconds = getattr(stamp, "sec", None)
        if seconds is None:
            seconds = getattr(stamp, "secs", 0)
        nanoseconds = getattr(stamp, "nanosec", None)
        if nanoseconds is None:
            nanoseconds = getattr(stamp, "nsecs", 0)
        if seconds or nanoseconds:
            return seconds + nanoseconds * 1e-9
    return recorded_ns * 1e-9


def read_rosbag(path) -> ArrayLogReader:
    path = os.fspath(path)
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        raise LogFormatError(
            path,
            "a ROS bag: reading it needs the rosbags library — "
            "pip install 'imuscope[ros]' (or pip install rosbags)",
        ) from exc
    bag = Path(path)
    if bag.is_file() and bag.suffix not in (".bag", ".db3", ".mcap"):
        raise LogFormatError(
            path,
            "a ROS bag must be named .bag (ROS 1), .db3 or .mcap (ROS 2) for rosbags to open it",
        )
    try:
        with AnyReader([bag], default_typestore=get_typestore(Stores.LATEST)) as reader:
            counts = {}
            for connection in reader.connections:
                counts.setdefault((connection.topic, connection.msgtype), 0)
                counts[(connection.topic, connection.msgtype)] += connection.msgcount
            imu_topics = sorted((c, t) for (t, kind), c in counts.items() if kind == IMU_TYPE)
            mag_topics = sorted((c, t) for (t, kind), c in counts.items() if kind == MAG_TYPE)
            if not imu_topics:
                found = ", ".join(f"{t} ({kind})" for (t, kind) in sorted(counts)) or "nothing"
                raise LogFormatError(
                    path, f"no sensor_msgs/Imu topic in the bag (found: {found[:400]})"
                )
            imu_topic = imu_topics[-1][1]
            mag_topic = mag_topics[-1][1] if mag_topics else None
            wanted = [c for c in reader.connections if c.topic in (imu_topic, mag_topic)]
            imu_rows, mag_rows = [], []
            for connection, recorded_ns, raw in reader.messages(connections=wanted):
                message = reader.deserialize(raw, connection.msgtype)
                t = _stamp_s(message, recorded_ns)
                if connection.topic == imu_topic:
                    w, a, q = (
                        message.angular_velocity,
                        message.linear_acceleration,
                        message.orientation,
                    )
                    has_q = float(message.orientation_covariance[0]) != -1.0
                    imu_rows.append(
                        (
                            t,
                            w.x,
                            w.y,
                            w.z,
                            a.x,
                            a.y,
                            a.z,
                            q.w if has_q else np.nan,
                            q.x if has_q else np.nan,
                            q.y if has_q else np.nan,
                            q.z if has_q else np.nan,
                        )
                    )
                else:
                    f = message.magnetic_field
                    mag_rows.append((t, f.x * 1e6, f.y * 1e6, f.z * 1e6))  # T → µT
    except LogFormatError:
        raise
    except Exception as exc:  # noqa: BLE001 — rosbags raises its own errors and many others on bad bytes
        raise LogFormatError(
            path, f"unreadable ROS bag ({type(exc).__name__}: {exc})"[:300]
        ) from exc
    if not imu_rows:
        raise LogFormatError(path, f"the topic {imu_topic} holds no message")
    imu = np.array(imu_rows, dtype=float).reshape(-1, 11)
    mag = np.array(mag_rows, dtype=float).reshape(-1, 4)
    extra = {}
    if np.isfinite(imu[:, 7]).any():
        extra = {f"onboard_q{axis}": (imu[:, 0], imu[:, 7 + j]) for j, axis in enumerate("wxyz")}
    block = merged_block(
        (imu[:, 0], imu[:, 1:4]),
        acc=(imu[:, 0], imu[:, 4:7]),
        mag=(mag[:, 0], mag[:, 1:4]) if len(mag) else None,
        extra=extra,
    )
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "ROS bag",
        "imu_topic": imu_topic,
        "magnetic_field_topic": mag_topic,
        "other_imu_topics": [t for _, t in imu_topics[:-1]],
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
        "time_origin_s": float(imu[0, 0]) if len(imu) else None,
    }
    return ArrayLogReader(path, block, header, "rosbag")
