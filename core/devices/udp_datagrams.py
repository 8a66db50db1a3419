"""One UDP datagram → one checked sample, or the reason it is refused (``imuscope.core.devices.udp``).

A datagram is one JSON object in ``imuscope.core.udp.stream``'s layout, signed (``imuscope.core.udp.auth``) when
the receiver has a key. Only the readings are taken: ``timestamp`` (s), ``seq`` (optional, a
whole number from 0), ``acc_g``, ``gyro_dps``, ``mag_gauss`` (each ``{"x", "y", "z"}``, optional:
a missing sensor is a sample without that reading). Everything is checked before anything is
used: JSON numbers only (no text, no booleans, no NaN or 1e400), whole ``seq`` numbers, time and
readings within what a 1056 can produce. Nothing raises but :class:`Rejected`, whose ``reason``
is short and fixed, so the receiver can count the reasons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from imuscope.core.devices.usb.packets import ACCEL_CLAMP_G, GYRO_CLAMP_DPS, MAG_CLAMP_GAUSS
from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import loads_strict
from imuscope.core.udp.auth import verify

MAX_DATAGRAM_BYTES = (
    8192  # imuscope's messages stay under 1300 bytes signed; anything far longer is not one
)
MAX_SEQ = 2**63 - 1
MAX_TIMESTAMP_S = 1e10  # beyond 300 years of device time (a Unix time stamp still fits)
CORRECTION_ROOM = 1.5
"""The sender's readings carry its host-side corrections (gyro offsets, the compass correction's
gains), so they may pass the 1056's clamps a little; half as much again is no 1056's reading."""
READING_LIMITS = {
    "acc_g": CORRECTION_ROOM * ACCEL_CLAMP_G,  # the 1056 reports at most ±5.1 g (spec §2.3)
    "gyro_dps": CORRECTION_ROOM * GYRO_CLAMP_DPS,  # ±400.1 °/s
    "mag_gauss": CORRECTION_ROOM * MAG_CLAMP_GAUSS,  # ±4.1 G
}
SENSORS = tuple(READING_LIMITS)
NOT_AUTHENTICATED = "not authenticated (no or a wrong hmac)"


class Rejected(ValueError):
    """A datagram refused; ``reason`` says why in a few words (the same words for the same fault)."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class Datagram:
    """A checked sample: the sender's ``seq`` (None when it sends none) and ``timestamp_s``, and
    the readings, each an (x, y, z) tuple or None."""

    seq: int | None
    timestamp_s: float
    acc_g: tuple | None
    gyro_dps: tuple | None
    mag_gauss: tuple | None


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _reading(message: dict, sensor: str):
    value = message.get(sensor)
    if value is None:
        return None
    if not isinstance(value, dict) or not all(_is_number(value.get(axis)) for axis in "xyz"):
        raise Rejected(f"{sensor} is not three numbers x, y, z")
    try:
        xyz = tuple(float(value[axis]) for axis in "xyz")
    except OverflowError:  # an integer of hundreds of digits
        raise Rejected(f"{sensor} beyond the sensor's range") from None
    if not all(math.isfinite(v) for v in xyz):
        raise Rejected(f"{sensor} holds a number that is not finite")
    if max(abs(v) for v in xyz) > READING_LIMITS[sensor]:
        raise Rejected(f"{sensor} beyond the sensor's range")
    return xyz


def parse_datagram(data: bytes, key: bytes | None = None) -> Datagram:
    """The sample in ``data``; Rejected with the reason when it is not a valid (and, with ``key``,
    authentic) one."""
    if len(data) > MAX_DATAGRAM_BYTES:
        raise Rejected("too long")
    if key is not None:
        data = verify(data, key)
        if data is None:
            raise Rejected(NOT_AUTHENTICATED)
    try:
        # no NaN, no repeated keys; numbers beyond range are left to the checks below, which name the field
        message = loads_strict(data.decode("utf-8"), "datagram", refuse_out_of_range=False)
    except (UnicodeDecodeError, LogFormatError):
        raise Rejected("not JSON") from None
    if not isinstance(message, dict):
        raise Rejected("not a JSON object")
    stamp = message.get("timestamp")
    if not _is_number(stamp):
        raise Rejected("no timestamp number")
    try:
        stamp = float(stamp)
    except OverflowError:
        raise Rejected("timestamp out of range") from None
    if not math.isfinite(stamp) or abs(stamp) > MAX_TIMESTAMP_S:
        raise Rejected("timestamp out of range")
    seq = message.get("seq")
    if seq is not None and (
        not isinstance(seq, int) or isinstance(seq, bool) or not 0 <= seq <= MAX_SEQ
    ):
        raise Rejected("seq is not a whole number from 0")
    return Datagram(seq, stamp, *(_reading(message, sensor) for sensor in SENSORS))
