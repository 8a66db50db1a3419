"""Import of Xsens MT Manager text exports (``.txt``, tab-separated, ``//`` header lines).

As MT Manager writes them::

    // Start Time: …
    // Update Rate: 100.0Hz
    // Filter Profile: human (46.1)
    // Firmware Version: 4.0.2
    PacketCounter	SampleTimeFine	Acc_X	Acc_Y	Acc_Z	Gyr_X	Gyr_Y	Gyr_Z	Mag_X	Mag_Y	Mag_Z	Quat_q0	Quat_q1	Quat_q2	Quat_q3

Units (MT Manager's defaults): ``Acc_*`` m/s² (specific force), ``Gyr_*`` rad/s, ``Mag_*`` in
arbitrary units normalised to the field at the magnetic calibration (≈ 1 where it was done):
taken as 50 µT a unit, a typical field (direction is what fusion needs). Time: ``SampleTimeFine``
(10 kHz ticks, 32-bit) when present, else ``PacketCounter`` (16-bit, unwrapped) over the
update rate. ``Quat_q0…q3`` is the device's own estimate (sensor→ENU, w first): kept as the
extra columns ``onboard_qw``…, not as a reference.
"""

from __future__ import annotations

import os
import re

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.logs.merge import merged_block
from imuscope.core.logs.tables import parse_table, read_text

FIELD_MICROTESLA_PER_AU = 50.0
TICKS_PER_S = 1e4


def looks_like_xsens(head_text: str) -> bool:
    lines = head_text.lstrip("\ufeff").splitlines()
    header = next((line for line in lines if line.strip() and not line.startswith("//")), "")
    columns = header.split("\t")
    return ("PacketCounter" in columns or "SampleTimeFine" in columns) and "Gyr_X" in columns


def _unwrap(counter: np.ndarray, modulus: float) -> np.ndarray:
    steps = np.diff(counter)
    steps = np.where(steps < 0, steps + modulus, steps)
    return np.concatenate([[0.0], np.cumsum(steps)]) + (counter[0] if len(counter) else 0.0)


def read_xsens(path) -> ArrayLogReader:
    path = os.fspath(path)
    text = read_text(path)
    comments = [line[2:].strip() for line in text.splitlines() if line.startswith("//")]
    table = parse_table(text, path, delimiter="\t", comment="//")
    index = {name: j for j, name in enumerate(table.columns)}

    def group(*names):
        return (
            table.values[:, [index[n] for n in names]] if all(n in index for n in names) else None
        )

    rate = next(
        (
            float(m.group(1))
            for c in comments
            if (m := re.search(r"Update Rate:\s*([\d.]+)\s*Hz", c))
        ),
        None,
    )
    if "SampleTimeFine" in index and np.isfinite(table.column("SampleTimeFine")).all():
        time_s = _unwrap(table.column("SampleTimeFine"), 2.0**32) / TICKS_PER_S
    elif "PacketCounter" in index and rate:
        time_s = _unwrap(table.column("PacketCounter"), 65536.0) / rate
    else:
        raise LogFormatError(
            path,
            "no SampleTimeFine column, and no PacketCounter with an '// Update Rate' line",
            line=1,
        )
    gyro = group("Gyr_X", "Gyr_Y", "Gyr_Z")
    if gyro is None:
        raise LogFormatError(
            path, "no Gyr_X, Gyr_Y and Gyr_Z columns (export the rate of turn)", line=1
        )
    acc = group("Acc_X", "Acc_Y", "Acc_Z")
    mag = group("Mag_X", "Mag_Y", "Mag_Z")
    quat = group("Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3")
    extra = (
        {}
        if quat is None
        else {f"onboard_q{a}": (time_s, quat[:, j]) for j, a in enumerate("wxyz")}
    )
    block = merged_block(
        (time_s, gyro),
        acc=None if acc is None else (time_s, acc),
        mag=None if mag is None else (time_s, mag * FIELD_MICROTESLA_PER_AU),
        extra=extra,
    )
    header = {
        "source_format": "Xsens MT Manager export",
        "xsens_header": comments,
        "sample_interval_ms": round(1e3 / rate, 4) if rate else None,
        "data_interval_ms": round(1e3 / rate, 4) if rate else None,
        "mag_units": f"a.u. (normalised field), taken as {FIELD_MICROTESLA_PER_AU:g} µT a unit",
    }
    return ArrayLogReader(path, block, header, "xsens-txt")
