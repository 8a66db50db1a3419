"""Import of the ASL dataset layout (EuRoC MAV, TUM-VI): ``mav0/imu0/data.csv``.

The IMU file (as the datasets' own tools write it)::

    #timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]

time in ns, angular rate in rad/s and specific force in m/s², sensor frame S. The reference,
where present: EuRoC's ``state_groundtruth_estimate0/data.csv`` (``p_RS_R_x [m]``…, ``q_RS_w []``…,
the IMU's pose in the reference frame R) or TUM-VI's ``mocap0/data.csv`` (the same ``p_RS_R`` and
``q_RS`` columns). ``q_RS`` rotates S into R: it is sensor→R, w-first, as imuscope's reference is —
but R is the motion capture's frame, not ENU (z up, heading arbitrary), so scores need the frames
aligned. The reference is interpolated at the IMU's instants. No magnetometer in either dataset.

Given the IMU file itself, the reference is looked for where the layout puts it (``../../``).
"""

from __future__ import annotations

import os

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.exportfiles import ExportFiles
from imuscope.core.logs.merge import merged_block
from imuscope.core.logs.tables import parse_table, read_text

IMU_COLUMNS = ("w_RS_S_x", "w_RS_S_y", "w_RS_S_z", "a_RS_S_x", "a_RS_S_y", "a_RS_S_z")
REFERENCES = ("state_groundtruth_estimate0/data.csv", "mocap0/data.csv", "vicon0/data.csv")


def looks_like_asl_imu(head_text: str) -> bool:
    first = head_text.lstrip("\ufeff").split("\n", 1)[0]
    return first.startswith("#timestamp") and all(name in first for name in IMU_COLUMNS)


def find_asl_imu(files: ExportFiles) -> str | None:
    """The ``imu0/data.csv`` of an ASL folder (the folder holding mav0, mav0 itself or imu0)."""
    for name in files.names:
        if name.endswith("imu0/data.csv") or name == "data.csv":
            if looks_like_asl_imu(files.head_text(name, 1024)):
                return name
    return None


def _columns_by_stem(table) -> dict:
    """Column stem (``w_RS_S_x``) → index, units in brackets ignored."""
    return {name.split("[")[0].strip().lstrip("#"): j for j, name in enumerate(table.columns)}


def _time_s(table, where) -> np.ndarray:
    time_ns = table.values[:, 0]
    if not len(time_ns):
        raise LogFormatError(where, "no rows", line=table.first_line)
    return (
        time_ns * 1e-9
    )  # ns → s; float64 keeps ~0.25 µs at today's epoch times, far below a sample


def read_asl(path, files: ExportFiles | None = None, imu_name: str | None = None) -> ArrayLogReader:
    """An ASL recording: ``path`` a folder (or zip) of the layout, or its ``imu0/data.csv``."""
    path = os.fspath(path)
    if files is None:  # the IMU file itself: its dataset folder is two levels up
        imu_where = path
        text = read_text(path)
        root = os.path.dirname(os.path.dirname(os.path.abspath(path)))
        reference = next(
            (os.path.join(root, r) for r in REFERENCES if os.path.isfile(os.path.join(root, r))),
            None,
        )
        reference_text = read_text(reference) if reference else None
    else:
        imu_name = imu_name or find_asl_imu(files)
        imu_where = files.where(imu_name)
        text = files.read_text(imu_name)
        prefix = imu_name[: -len("imu0/data.csv")]
        reference = next((prefix + r for r in REFERENCES if prefix + r in files.names), None)
        reference_text = files.read_text(reference) if reference else None
        reference = files.where(reference) if reference else None
    imu = parse_table(text, imu_where)
    stems = _columns_by_stem(imu)
    missing = [c for c in IMU_COLUMNS if c not in stems]
    if missing:
        raise LogFormatError(imu_where, f"ASL IMU file lacks {', '.join(missing)}", line=1)
    t = _time_s(imu, imu_where)
    gyro = imu.values[:, [stems[c] for c in IMU_COLUMNS[:3]]]
    acc = imu.values[:, [stems[c] for c in IMU_COLUMNS[3:]]]
    truth = {}
    if reference_text:
        ref = parse_table(reference_text, reference)
        ref_stems = _columns_by_stem(ref)
        quat_names, pos_names = (
            ("q_RS_w", "q_RS_x", "q_RS_y", "q_RS_z"),
            ("p_RS_R_x", "p_RS_R_y", "p_RS_R_z"),
        )
        if all(c in ref_stems for c in quat_names):
            ref_t = _time_s(ref, reference)
            truth["true_quat"] = (ref_t, ref.values[:, [ref_stems[c] for c in quat_names]])
            if all(c in ref_stems for c in pos_names):
                truth["true_pos_m"] = (ref_t, ref.values[:, [ref_stems[c] for c in pos_names]])
    block = merged_block((t, gyro), acc=(t, acc), **truth)
    steps = np.diff(block.time_s)
    interval_ms = round(1e3 * float(np.median(steps)), 4) if len(steps) else None
    header = {
        "source_format": "ASL (EuRoC / TUM-VI)",
        "imu_file": imu_where,
        "time_origin_s": float(np.nanmin(t)),
        "sample_interval_ms": interval_ms,
        "data_interval_ms": interval_ms,
        "has_truth": "true_quat" in truth,
        "reference_frame": "other" if truth else None,
        "reference": (
            f"{reference}: q_RS (sensor→motion-capture frame, not ENU), p_RS_R m"
            if truth
            else "none"
        ),
    }
    return ArrayLogReader(path, block, header, "asl")
