"""Import of RepoIMU trials (Szczęsna et al. 2016: T-stick and pendulum, Vicon reference).

``;``-separated, two header lines, as the dataset's files are::

    Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;
    ;W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;

time s, the Vicon orientation quaternion (w first; all four zero where the markers were not
seen), accelerometer m/s², gyroscope rad/s, magnetometer normalised (≈ 1; taken as 50 µT a
unit). The Vicon quaternion is the reference attitude; it is in the motion capture's world frame
and of the marker body, not sensor→ENU: scores need both frames aligned.
"""

from __future__ import annotations

import os

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.merge import merged_block
from imuscope.core.logs.tables import parse_table, read_text

FIELD_MICROTESLA_PER_UNIT = 50.0


def looks_like_repoimu(head_text: str) -> bool:
    lines = head_text.lstrip("\ufeff").splitlines()
    return (
        len(lines) >= 2
        and lines[0].startswith("Time (s);Vicon Orientation")
        and lines[1].startswith(";W;X;Y;Z")
    )


def read_repoimu(path) -> ArrayLogReader:
    path = os.fspath(path)
    table = parse_table(read_text(path), path, header_lines=2, delimiter=";")
    if table.values.shape[1] < 14:
        raise LogFormatError(
            path, f"RepoIMU file with {table.values.shape[1]} columns, expected 14", line=2
        )
    values = table.values
    time_s = values[:, 0]
    quat = values[:, 1:5].copy()
    quat[np.all(quat == 0, axis=1)] = np.nan  # markers not seen
    block = merged_block(
        (time_s, values[:, 8:11]),
        acc=(time_s, values[:, 5:8]),
        mag=(time_s, values[:, 11:14] * FIELD_MICROTESLA_PER_UNIT),
        true_quat=(time_s, quat),
    )
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "RepoIMU",
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
        "has_truth": bool(np.isfinite(block.true_quat).all(axis=1).any()),
        "reference_frame": "other",
        "reference": "Vicon orientation (motion-capture world, marker body: not sensor→ENU)",
    }
    return ArrayLogReader(path, block, header, "repoimu-csv")
