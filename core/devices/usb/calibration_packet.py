"""The 1056's factory calibration: the 0x80 packet it sends in reply to READCALIB, both ways.

Layout (spec phidget1056-usb.md §2.4), 61 bytes:

- byte 0: 0x80
- bytes 1–21: accelerometer axes k = 0..2, 7 bytes each at 1 + 7k
- bytes 22–42: gyroscope axes k = 0..2, 7 bytes each at 22 + 7k
  (within a block at b: gain1 = 12 bits from b and the high nibble of b+1, gain2 = 12 bits from
  the low nibble of b+1 and b+2, offset = 16-bit big-endian at b+3, factor1 = b+5, factor2 = b+6)
- bytes 43–48: not used by any known host library
- bytes 49–60: compass axes j = 0..2: offset (signed 16-bit BE at 49 + 4j), gain (unsigned 16-bit
  BE at 51 + 4j)

The gyroscope gains of NEG_GAIN firmware (device versions 200–299) are signed 12-bit numbers; every
other gain is unsigned. :func:`parse_calibration_packet` never raises on bad bytes: it returns None
and a reason. :func:`encode_calibration_packet` is its exact inverse for representable values
(the fake device uses it).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

CALIBRATION_PACKET_TYPE = 0x80
CALIBRATION_PACKET_BYTES = 61
ACCEL_BLOCK_START = 1
GYRO_BLOCK_START = 22
COMPASS_BLOCK_START = 49
AXIS_BLOCK_BYTES = 7


@dataclass(frozen=True)
class DeviceCalibration:
    """The factory calibration of one 1056, decoded to the numbers the conversion formulas use.

    Every field is a tuple of 3 floats/ints, one per axis (x, y, z):
    accel_gain_pos / accel_gain_neg: gain for positive / negative values (unitless, ~0.8–1.2)
    accel_offset_g: offset in g (−0.5…+0.5), subtracted after the raw→g step
    accel_factor1 / accel_factor2: cross-axis factors (−0.1…+0.1)
    gyro_gain_pos / gyro_gain_neg: unitless, ~0.8–1.2 (NEG_GAIN firmware: ±0.9…1.1, may be negative)
    gyro_offset_counts: ADC counts added before the counts→°/s step (signed 16-bit)
    gyro_factor1 / gyro_factor2: cross-axis factors (−0.05…+0.05)
    compass_offset_counts: ADC counts (signed 16-bit)
    compass_gain_counts_per_gauss: ADC counts per gauss (~4965; plausible 2500…6068)
    """

    accel_gain_pos: tuple = (1.0, 1.0, 1.0)
    accel_gain_neg: tuple = (1.0, 1.0, 1.0)
    accel_offset_g: tuple = (0.0, 0.0, 0.0)
    accel_factor1: tuple = (0.0, 0.0, 0.0)
    accel_factor2: tuple = (0.0, 0.0, 0.0)
    gyro_gain_pos: tuple = (1.0, 1.0, 1.0)
    gyro_gain_neg: tuple = (1.0, 1.0, 1.0)
    gyro_offset_counts: tuple = (0, 0, 0)
    gyro_factor1: tuple = (0.0, 0.0, 0.0)
    gyro_factor2: tuple = (0.0, 0.0, 0.0)
    compass_offset_counts: tuple = (0, 0, 0)
    compass_gain_counts_per_gauss: tuple = (4965, 4965, 4965)

    def as_dict(self) -> dict:
        """JSON-able form (for the log header's calibration entry)."""
        return {name: [float(v) for v in values] for name, values in asdict(self).items()}


def is_neg_gain_version(device_version: int) -> bool:
    """True for the 1056 'NEG_GAIN' firmware (device versions 200–299): signed gyro gains."""
    return 200 <= int(device_version) < 300


# --- field codecs (each pair is exactly inverse on its integer grid) -----------------------------


def _gain_from_u12(n: int) -> float:
    return n / 10240.0 + 0.8


def _u12_from_gain(gain: float) -> int:
    n = int(round((gain - 0.8) * 10240.0))
    if not 0 <= n <= 0xFFF:
        raise ValueError(
            f"gain {gain} outside the unsigned 12-bit range 0.8…{_gain_from_u12(0xFFF):.4f}"
        )
    return n


def _gain_from_s12(n: int) -> float:
    if n >= 0x800:
        n -= 0x1000
    return n / 10240.0 + 0.9 if n > 0 else n / 10240.0 - 0.9


def _s12_from_gain(gain: float) -> int:
    if gain > 0:
        n = int(round((gain - 0.9) * 10240.0))
        if not 1 <= n <= 0x7FF:
            raise ValueError(
                f"NEG_GAIN gain {gain} outside +{_gain_from_s12(1):.5f}…+{_gain_from_s12(0x7FF):.5f}"
            )
    else:
        n = int(round((gain + 0.9) * 10240.0))
        if not -0x800 <= n <= 0:
            raise ValueError(f"NEG_GAIN gain {gain} outside {_gain_from_s12(0x800):.5f}…−0.9")
    return n & 0xFFF


def _s16(high: int, low: int) -> int:
    value = (high << 8) | low
    return value - 0x10000 if value >= 0x8000 else value


def _parse_axis_block(
    packet: bytes,
    start: int,
    signed_gain: bool,
    offset_kind: str,
    factor_scale: float,
    factor_bias: float,
):
    b = packet[start : start + AXIS_BLOCK_BYTES]
    raw_gain1 = (b[0] << 4) | (b[1] >> 4)
    raw_gain2 = ((b[1] & 0x0F) << 8) | b[2]
    gain_of = _gain_from_s12 if signed_gain else _gain_from_u12
    if offset_kind == "accel":
        offset = ((b[3] << 8) | b[4]) / 65535.0 - 0.5
    else:
        offset = _s16(b[3], b[4])
    factor1 = b[5] / factor_scale - factor_bias
    factor2 = b[6] / factor_scale - factor_bias
    return gain_of(raw_gain1), gain_of(raw_gain2), offset, factor1, factor2


def parse_calibration_packet(
    packet: bytes, neg_gain: bool = False
) -> tuple[DeviceCalibration | None, str | None]:
    """Decode a 0x80 packet. Returns (calibration, None) or (None, what is wrong). Never raises."""
    packet = bytes(packet)
    if len(packet) < CALIBRATION_PACKET_BYTES:
        return (
            None,
            f"calibration packet has {len(packet)} bytes, expected {CALIBRATION_PACKET_BYTES}",
        )
    if packet[0] != CALIBRATION_PACKET_TYPE:
        return None, f"packet type 0x{packet[0]:02x} is not a calibration packet (0x80)"
    accel = [
        _parse_axis_block(
            packet, ACCEL_BLOCK_START + AXIS_BLOCK_BYTES * k, False, "accel", 1280.0, 0.1
        )
        for k in range(3)
    ]
    gyro = [
        _parse_axis_block(
            packet, GYRO_BLOCK_START + AXIS_BLOCK_BYTES * k, neg_gain, "gyro", 2560.0, 0.05
        )
        for k in range(3)
    ]
    compass_offset = []
    compass_gain = []
    for j in range(3):
        at = COMPASS_BLOCK_START + 4 * j
        compass_offset.append(_s16(packet[at], packet[at + 1]))
        compass_gain.append((packet[at + 2] << 8) | packet[at + 3])
    column = lambda rows, i: tuple(row[i] for row in rows)  # noqa: E731
    return DeviceCalibration(
        accel_gain_pos=column(accel, 0),
        accel_gain_neg=column(accel, 1),
        accel_offset_g=column(accel, 2),
        accel_factor1=column(accel, 3),
        accel_factor2=column(accel, 4),
        gyro_gain_pos=column(gyro, 0),
        gyro_gain_neg=column(gyro, 1),
        gyro_offset_counts=column(gyro, 2),
        gyro_factor1=column(gyro, 3),
        gyro_factor2=column(gyro, 4),
        compass_offset_counts=tuple(compass_offset),
        compass_gain_counts_per_gauss=tuple(compass_gain),
    ), None


def _u8_from_factor(value: float, scale: float, bias: float) -> int:
    n = int(round((value + bias) * scale))
    if not 0 <= n <= 0xFF:
        raise ValueError(f"cross-axis factor {value} outside ±{bias}")
    return n


def _encode_axis_block(
    gain_pos, gain_neg, offset, factor1, factor2, signed_gain, offset_kind, scale, bias
) -> bytes:
    encode_gain = _s12_from_gain if signed_gain else _u12_from_gain
    g1, g2 = encode_gain(gain_pos), encode_gain(gain_neg)
    if offset_kind == "accel":
        n = int(round((offset + 0.5) * 65535.0))
        if not 0 <= n <= 0xFFFF:
            raise ValueError(f"accelerometer offset {offset} g outside ±0.5 g")
    else:
        n = int(offset)
        if not -0x8000 <= n <= 0x7FFF:
            raise ValueError(f"gyro offset {offset} counts outside signed 16 bits")
        n &= 0xFFFF
    return bytes(
        [
            g1 >> 4,
            ((g1 & 0x0F) << 4) | (g2 >> 8),
            g2 & 0xFF,
            n >> 8,
            n & 0xFF,
            _u8_from_factor(factor1, scale, bias),
            _u8_from_factor(factor2, scale, bias),
        ]
    )


def encode_calibration_packet(calibration: DeviceCalibration, neg_gain: bool = False) -> bytes:
    """The 61-byte 0x80 packet a device with ``calibration`` sends (inverse of the parser).

    Values are rounded to the packet's integer grid; raises ValueError when one does not fit.
    """
    c = calibration
    out = bytearray(CALIBRATION_PACKET_BYTES)
    out[0] = CALIBRATION_PACKET_TYPE
    for k in range(3):
        at = ACCEL_BLOCK_START + AXIS_BLOCK_BYTES * k
        out[at : at + 7] = _encode_axis_block(
            c.accel_gain_pos[k],
            c.accel_gain_neg[k],
            c.accel_offset_g[k],
            c.accel_factor1[k],
            c.accel_factor2[k],
            False,
            "accel",
            1280.0,
            0.1,
        )
        at = GYRO_BLOCK_START + AXIS_BLOCK_BYTES * k
        out[at : at + 7] = _encode_axis_block(
            c.gyro_gain_pos[k],
            c.gyro_gain_neg[k],
            c.gyro_offset_counts[k],
            c.gyro_factor1[k],
            c.gyro_factor2[k],
            neg_gain,
            "gyro",
            2560.0,
            0.05,
        )
    for j in range(3):
        at = COMPASS_BLOCK_START + 4 * j
        offset = int(c.compass_offset_counts[j])
        gain = int(c.compass_gain_counts_per_gauss[j])
        if not -0x8000 <= offset <= 0x7FFF or not 0 <= gain <= 0xFFFF:
            raise ValueError(
                f"compass axis {j}: offset {offset} or gain {gain} does not fit 16 bits"
            )
        offset &= 0xFFFF
        out[at : at + 4] = bytes([offset >> 8, offset & 0xFF, gain >> 8, gain & 0xFF])
    return bytes(out)


def typical_calibration(seed: int = 0, neg_gain: bool = False) -> DeviceCalibration:
    """A plausible, exactly representable factory calibration (for the fake device and tests).

    Gains within a few per cent of 1, small offsets and cross-axis terms, compass gains near 4965
    counts/gauss. With ``neg_gain`` the gyro's y axis gets negative gains, as NEG_GAIN firmware allows.
    """
    rng = np.random.default_rng(seed)

    accel_gain_pos = tuple(
        _gain_from_u12(_u12_from_gain(g)) for g in 1.0 + rng.uniform(-0.03, 0.03, 3)
    )
    accel_gain_neg = tuple(
        _gain_from_u12(_u12_from_gain(g)) for g in 1.0 + rng.uniform(-0.03, 0.03, 3)
    )
    accel_offset = tuple(
        ((int(round((o + 0.5) * 65535.0))) / 65535.0 - 0.5) for o in rng.uniform(-0.02, 0.02, 3)
    )
    factor = lambda scale, bias, size: tuple(
        int(round((f + bias) * scale)) / scale - bias  # noqa: E731
        for f in rng.uniform(-size, size, 3)
    )
    if neg_gain:
        signs = (1.0, -1.0, 1.0)
        gyro_gain_pos = tuple(
            _gain_from_s12(_s12_from_gain(s * g))
            for s, g in zip(signs, 1.0 + rng.uniform(-0.03, 0.03, 3))
        )
        gyro_gain_neg = tuple(
            _gain_from_s12(_s12_from_gain(s * g))
            for s, g in zip(signs, 1.0 + rng.uniform(-0.03, 0.03, 3))
        )
    else:
        gyro_gain_pos = tuple(
            _gain_from_u12(_u12_from_gain(g)) for g in 1.0 + rng.uniform(-0.03, 0.03, 3)
        )
        gyro_gain_neg = tuple(
            _gain_from_u12(_u12_from_gain(g)) for g in 1.0 + rng.uniform(-0.03, 0.03, 3)
        )
    return DeviceCalibration(
        accel_gain_pos=accel_gain_pos,
        accel_gain_neg=accel_gain_neg,
        accel_offset_g=accel_offset,
        accel_factor1=factor(1280.0, 0.1, 0.01),
        accel_factor2=factor(1280.0, 0.1, 0.01),
        gyro_gain_pos=gyro_gain_pos,
        gyro_gain_neg=gyro_gain_neg,
        gyro_offset_counts=tuple(int(v) for v in rng.integers(-60, 61, 3)),
        gyro_factor1=factor(2560.0, 0.05, 0.005),
        gyro_factor2=factor(2560.0, 0.05, 0.005),
        compass_offset_counts=tuple(int(v) for v in rng.integers(-150, 151, 3)),
        compass_gain_counts_per_gauss=tuple(int(v) for v in rng.integers(4800, 5100, 3)),
    )
