"""Bytes ↔ readings for the PhidgetSpatial 1056, kept apart from any USB I/O.

- :func:`parse_data_packet` / :func:`build_data_packet`: the 0x00 data packet's bytes
  (spec phidget1056-usb.md §2.1) ↔ raw 16-bit counts, compass-valid flags and the ms counter.
- :class:`Converter`: raw counts ↔ g, °/s and gauss through a device's factory calibration with
  the vendor library's formulas, axis signs and saturation rules (§2.2, §2.3). ``to_counts`` is the
  exact inverse of ``to_physical`` up to the rounding to whole counts (the fake device uses it).
- :class:`StreamDecoder`: a stream of packets (with host arrival times) → :class:`SampleBlock` s
  with the device's own timestamps (§2.5), joined across counter wraps and replugs so the timeline
  never goes backwards, plus counters. It **never raises on bad bytes**: it counts them in
  ``bad_packets`` and keeps the reason in ``rejects``.

Column order of a raw sample (N, 9): accel x, y, z, gyro x, y, z, compass x, y, z (unsigned counts).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from imuscope.core.devices.usb.calibration_packet import (
    CALIBRATION_PACKET_TYPE,
    DeviceCalibration,
    parse_calibration_packet,
)
from imuscope.core.samples import SampleBlock

DATA_PACKET_TYPE = 0x00
INPUT_REPORT_BYTES = 61
SAMPLE_INTERVAL_MS = 4  # the 1056 samples every 4 ms
PACKET_INTERVAL_MS = 8  # and sends a packet every 8 ms (bInterval 8)
MAX_SAMPLES_PER_PACKET = 3
WORDS_PER_SAMPLE = 9
BYTES_PER_SAMPLE = 18
HEADER_BYTES = 4

ACCEL_ZERO_COUNTS = 32767
ACCEL_COUNTS_PER_G = 4369.0  # 65535 / 15: ratiometric, Vdd/15 per g
GYRO_ZERO_COUNTS = 24427  # 1.23 V zero-rate output on a 3.3 V 16-bit ADC
GYRO_COUNTS_PER_DPS = 49.6477  # 2.5 mV per °/s
COMPASS_ZERO_COUNTS = 32767
COMPASS_RAW_MIN = 3277  # 0.165 V: below this the compass axis is out of its window
COMPASS_RAW_MAX = 62258  # 3.135 V
COMPASS_GAIN_PLAUSIBLE = (2500, 6068)  # device calibration outside this is not trusted
COMPASS_OFFSET_PLAUSIBLE = 5460

ACCEL_LIMIT_G, ACCEL_CLAMP_G = 5.0, 5.1  # beyond the limit: saturated, value clamped
GYRO_LIMIT_DPS, GYRO_CLAMP_DPS = 400.0, 400.1
MAG_LIMIT_GAUSS, MAG_CLAMP_GAUSS = 4.0, 4.1

# For axis k, the vendor's cross-axis terms use factor1 × the first other axis and factor2 × the
# second other axis: x ← (y, z), y ← (x, z), z ← (x, y).
_OTHER1 = np.array([1, 0, 0])
_OTHER2 = np.array([2, 2, 1])
_GYRO_SIGN = np.array([-1.0, 1.0, -1.0])  # gyro x and z are inverted relative to the ADC
_ACCEL_SIGN = np.array([1.0, -1.0, 1.0])  # accelerometer y is inverted


# --- the data packet's bytes ---------------------------------------------------------------------


@dataclass
class RawDataPacket:
    """A data packet's content: counter_ms (0..65535), raw (n, 9) uint16 counts, compass_valid (n,)."""

    counter_ms: int
    raw: np.ndarray
    compass_valid: np.ndarray

    @property
    def n_samples(self) -> int:
        return int(self.raw.shape[0])


def parse_data_packet(packet: bytes) -> tuple[RawDataPacket | None, str | None]:
    """Split a 0x00 packet into counts. Returns (packet, None) or (None, the problem). Never raises."""
    if len(packet) < HEADER_BYTES:
        return None, f"packet of {len(packet)} bytes is shorter than its {HEADER_BYTES}-byte header"
    if packet[0] != DATA_PACKET_TYPE:
        return None, f"packet type 0x{packet[0]:02x} is not a data packet"
    words = packet[1] & 0x1F
    if words % WORDS_PER_SAMPLE or words > WORDS_PER_SAMPLE * MAX_SAMPLES_PER_PACKET:
        return None, f"data word count {words} is not 0, 9, 18 or 27"
    n = words // WORDS_PER_SAMPLE
    needed = HEADER_BYTES + BYTES_PER_SAMPLE * n
    if len(packet) < needed:
        return None, f"packet of {len(packet)} bytes cannot hold its {n} samples ({needed} bytes)"
    raw = np.frombuffer(packet, dtype=">u2", count=WORDS_PER_SAMPLE * n, offset=HEADER_BYTES)
    flags = packet[1]
    compass_valid = np.array([bool(flags & (0x80 >> i)) for i in range(n)], dtype=bool)
    return RawDataPacket(
        (packet[2] << 8) | packet[3],
        raw.reshape(n, WORDS_PER_SAMPLE).astype(np.int64),
        compass_valid,
    ), None


def build_data_packet(
    counter_ms: int, raw, compass_valid, length: int = INPUT_REPORT_BYTES
) -> bytes:
    """The bytes of a data packet (zero-padded to ``length``): inverse of :func:`parse_data_packet`."""
    raw = np.asarray(raw, dtype=np.int64).reshape(-1, WORDS_PER_SAMPLE)
    n = raw.shape[0]
    if n > MAX_SAMPLES_PER_PACKET:
        raise ValueError(f"a packet holds at most {MAX_SAMPLES_PER_PACKET} samples, got {n}")
    flags = WORDS_PER_SAMPLE * n
    for i, valid in enumerate(np.asarray(compass_valid, dtype=bool).reshape(n)):
        if valid:
            flags |= 0x80 >> i
    counter_ms = int(counter_ms) & 0xFFFF
    body = np.clip(raw, 0, 0xFFFF).astype(">u2").tobytes()
    packet = bytes([DATA_PACKET_TYPE, flags, counter_ms >> 8, counter_ms & 0xFF]) + body
    return packet + bytes(max(0, length - len(packet)))


# --- counts ↔ physical units ---------------------------------------------------------------------


@dataclass
class PhysicalReadings:
    """Converted samples: values (N, 3) in g, °/s, gauss and per-sample saturation flags (N,)."""

    acc_g: np.ndarray
    gyro_dps: np.ndarray
    mag_gauss: np.ndarray
    acc_saturated: np.ndarray
    gyro_saturated: np.ndarray
    mag_saturated: np.ndarray


class Converter:
    """Raw counts ↔ physical units for one device's factory calibration (vectorised, (N, 9))."""

    def __init__(self, calibration: DeviceCalibration):
        c = calibration
        self.calibration = c
        self._acc_g1 = np.array(c.accel_gain_pos, float)
        self._acc_g2 = np.array(c.accel_gain_neg, float)
        self._acc_off = np.array(c.accel_offset_g, float)
        self._acc_f1 = np.array(c.accel_factor1, float)
        self._acc_f2 = np.array(c.accel_factor2, float)
        self._gyr_g1 = np.array(c.gyro_gain_pos, float)
        self._gyr_g2 = np.array(c.gyro_gain_neg, float)
        self._gyr_off = np.array(c.gyro_offset_counts, float)
        self._gyr_f1 = np.array(c.gyro_factor1, float)
        self._gyr_f2 = np.array(c.gyro_factor2, float)
        self._mag_off = np.array(c.compass_offset_counts, float)
        self._mag_gain = np.array(c.compass_gain_counts_per_gauss, float)
        low, high = COMPASS_GAIN_PLAUSIBLE
        self._mag_cal_ok = (
            (self._mag_gain >= low)
            & (self._mag_gain <= high)
            & (np.abs(self._mag_off) <= COMPASS_OFFSET_PLAUSIBLE)
        )
        # Branch matrices for the inverse: for each of the 8 choices of (gain1 | gain2) per axis,
        # the linear map is fixed, so invert it once here.
        self._acc_inverse = self._branch_inverses(
            self._acc_g1, self._acc_g2, self._acc_f1, self._acc_f2, +1.0
        )
        self._gyr_inverse = self._branch_inverses(
            self._gyr_g1, self._gyr_g2, self._gyr_f1, self._gyr_f2, -1.0
        )
        self._prepare_forward()

    # forward ------------------------------------------------------------------------------------
    def _prepare_forward(self) -> None:
        # counts → pre-gain values for all 9 columns in one multiply-add: accel u (g, offset
        # removed, y inverted), gyro v (°/s, x and z inverted, offset added), compass (gauss, inverted)
        scale = np.empty(9)
        bias = np.empty(9)
        scale[0:3] = _ACCEL_SIGN / ACCEL_COUNTS_PER_G
        bias[0:3] = -_ACCEL_SIGN * ACCEL_ZERO_COUNTS / ACCEL_COUNTS_PER_G - self._acc_off
        scale[3:6] = _GYRO_SIGN / GYRO_COUNTS_PER_DPS
        bias[3:6] = (-_GYRO_SIGN * GYRO_ZERO_COUNTS + self._gyr_off) / GYRO_COUNTS_PER_DPS
        scale[6:9] = -1.0 / self._mag_gain
        bias[6:9] = (COMPASS_ZERO_COUNTS + self._mag_off) / self._mag_gain
        self._scale, self._bias = scale, bias
        # cross-axis terms as matrices with a zero diagonal: row k holds factor1 at the first other
        # axis and factor2 at the second (x ← y, z; y ← x, z; z ← x, y)
        self._acc_cross = np.zeros((3, 3))
        self._gyr_cross = np.zeros((3, 3))
        for k in range(3):
            self._acc_cross[k, _OTHER1[k]], self._acc_cross[k, _OTHER2[k]] = (
                self._acc_f1[k],
                self._acc_f2[k],
            )
            self._gyr_cross[k, _OTHER1[k]], self._gyr_cross[k, _OTHER2[k]] = (
                -self._gyr_f1[k],
                -self._gyr_f2[k],
            )
        self._acc_cross_t = self._acc_cross.T.copy()
        self._gyr_cross_t = self._gyr_cross.T.copy()
        self._all_mag_cal_ok = bool(self._mag_cal_ok.all())

    def to_physical(self, raw) -> PhysicalReadings:
        """Counts (N, 9) → readings; compass values are computed for every sample (flags are the caller's).

        Accelerometer: X = u0·(u0>0 ? g1 : g2) + u1·f1 + u2·f2 (and likewise per axis).
        Gyroscope: R0 = v0·G0 − v1·f1 − v2·f2 with G = g1 when v·g1 > 0, else g2.
        Compass: B = −(raw − 32767 − offset) / gain. Limits and clamping as in the module constants.
        """
        raw = np.asarray(raw).reshape(-1, WORDS_PER_SAMPLE)
        x = raw * self._scale + self._bias
        u, v, mag = x[:, 0:3], x[:, 3:6], x[:, 6:9]
        acc = u * np.where(u > 0, self._acc_g1, self._acc_g2) + u @ self._acc_cross_t
        gyro = (
            v * np.where(v * self._gyr_g1 > 0, self._gyr_g1, self._gyr_g2) + v @ self._gyr_cross_t
        )
        m_raw = raw[:, 6:9]
        bad_axis = (m_raw < COMPASS_RAW_MIN) | (m_raw > COMPASS_RAW_MAX)
        if not self._all_mag_cal_ok:
            bad_axis |= ~self._mag_cal_ok
        over = np.abs(mag) > MAG_LIMIT_GAUSS
        if bad_axis.any() or over.any():
            pinned_sign = np.where(
                m_raw > COMPASS_ZERO_COUNTS, -1.0, 1.0
            )  # high counts: negative field
            mag = np.where(bad_axis, pinned_sign * MAG_CLAMP_GAUSS, mag)
            over = np.abs(mag) > MAG_LIMIT_GAUSS
            mag = np.where(over, np.sign(mag) * MAG_CLAMP_GAUSS, mag)
            mag_saturated = (bad_axis | over).any(
                axis=1
            )  # one bad axis spoils the sample (vendor loop stops)
        else:
            mag = mag.copy()
            mag_saturated = np.zeros(raw.shape[0], dtype=bool)
        acc_saturated = (np.abs(acc) > ACCEL_LIMIT_G).any(axis=1)
        if acc_saturated.any():
            acc = np.clip(acc, -ACCEL_CLAMP_G, ACCEL_CLAMP_G)
        gyro_saturated = (np.abs(gyro) > GYRO_LIMIT_DPS).any(axis=1)
        if gyro_saturated.any():
            gyro = np.clip(gyro, -GYRO_CLAMP_DPS, GYRO_CLAMP_DPS)
        return PhysicalReadings(acc, gyro, mag, acc_saturated, gyro_saturated, mag_saturated)

    # inverse ------------------------------------------------------------------------------------
    @staticmethod
    def _branch_inverses(g1, g2, f1, f2, cross_sign):
        inverses = []
        for branch in range(8):
            use_g2 = np.array([(branch >> k) & 1 for k in range(3)], dtype=bool)
            matrix = np.zeros((3, 3))
            for k in range(3):
                matrix[k, k] = g2[k] if use_g2[k] else g1[k]
                matrix[k, _OTHER1[k]] += cross_sign * f1[k]
                matrix[k, _OTHER2[k]] += cross_sign * f2[k]
            inverses.append((use_g2, np.linalg.inv(matrix)))
        return inverses

    @staticmethod
    def _solve_piecewise(target, inverses, uses_gain1):
        """x with F(x) = target for the piecewise-linear F; uses_gain1(x) says which branch x is on."""
        solution = np.full_like(target, np.nan)
        unsolved = np.ones(target.shape[0], dtype=bool)
        for use_g2, inverse in inverses:
            if not unsolved.any():
                break
            candidate = target[unsolved] @ inverse.T
            # a value at the branch boundary (≈ 0) is consistent with either gain
            consistent = np.all(
                (uses_gain1(candidate) != use_g2) | (np.abs(candidate) < 1e-9), axis=1
            )
            rows = np.flatnonzero(unsolved)[consistent]
            solution[rows] = candidate[consistent]
            unsolved[rows] = False
        if unsolved.any():  # only for degenerate calibrations: take the gain1 branch
            solution[unsolved] = target[unsolved] @ inverses[0][1].T
        return solution

    def to_counts(self, acc_g, gyro_dps, mag_gauss) -> np.ndarray:
        """Readings (N, 3) each → counts (N, 9), rounded and clipped to 0..65535. NaN → 0 counts."""
        acc = np.nan_to_num(np.asarray(acc_g, dtype=float).reshape(-1, 3))
        gyro = np.nan_to_num(np.asarray(gyro_dps, dtype=float).reshape(-1, 3))
        mag = np.asarray(mag_gauss, dtype=float).reshape(-1, 3)
        u = self._solve_piecewise(acc, self._acc_inverse, lambda x: x > 0)
        v = self._solve_piecewise(gyro, self._gyr_inverse, lambda x: x * self._gyr_g1 > 0)
        raw = np.empty((acc.shape[0], WORDS_PER_SAMPLE))
        raw[:, 0:3] = (u + self._acc_off) * _ACCEL_SIGN * ACCEL_COUNTS_PER_G + ACCEL_ZERO_COUNTS
        raw[:, 3:6] = GYRO_ZERO_COUNTS + _GYRO_SIGN * (v * GYRO_COUNTS_PER_DPS - self._gyr_off)
        raw[:, 6:9] = np.where(
            np.isfinite(mag), COMPASS_ZERO_COUNTS + self._mag_off - mag * self._mag_gain, 0.0
        )
        return np.clip(np.rint(raw), 0, 0xFFFF).astype(np.int64)

    def count_size(self) -> tuple[float, float, float]:
        """The largest change one count can make in g, °/s and gauss (for 'within one count' checks)."""
        acc = (
            np.maximum(self._acc_g1, self._acc_g2).max()
            + np.abs(self._acc_f1).max()
            + np.abs(self._acc_f2).max()
        ) / ACCEL_COUNTS_PER_G
        gyro = (
            np.maximum(np.abs(self._gyr_g1), np.abs(self._gyr_g2)).max()
            + np.abs(self._gyr_f1).max()
            + np.abs(self._gyr_f2).max()
        ) / GYRO_COUNTS_PER_DPS
        return float(acc), float(gyro), float(1.0 / self._mag_gain.min())


# --- the stream --------------------------------------------------------------------------------


class StreamDecoder:
    """Packets → sample blocks with a monotonic device timeline, and the counters that go with it.

    Timestamps (spec §2.5): the first packet of a connection sets the packet time T to 0; each later
    packet adds (counter − previous counter) mod 65536 ms; sample i of a packet is at T + (i+1)·4 ms.
    After :meth:`mark_reconnect` the next connection's timeline (its counter restarts) continues from
    the last sample, shifted by the host time that passed while unplugged, so it never goes back.
    A sample that would still land before its predecessor (a firmware packing more samples than the
    counter allows for) is held at its predecessor's time.

    Attributes: ``calibration`` (None until a 0x80 packet or the constructor provides one),
    ``counters`` (dict of the DeviceCounters fields this stage knows), ``rejects`` (Counter of
    reasons for bad packets), ``ignored_before_calibration``.
    """

    LATE_THRESHOLD_S = 0.1  # a packet arriving this much later than its device time implies is late

    def __init__(self, calibration: DeviceCalibration | None = None, neg_gain: bool = False):
        self.neg_gain = neg_gain
        self.calibration = None
        self._converter = None
        if calibration is not None:
            self.set_calibration(calibration)
        self.counters = {
            "packets": 0,
            "bad_packets": 0,
            "counter_gaps": 0,
            "lost_samples": 0,
            "compass_dropouts": 0,
            "saturated": 0,
            "late_packets": 0,
        }
        self.rejects: Counter = Counter()
        self.last_reject: str | None = None
        self.ignored_before_calibration = 0
        self.calibration_packets = 0
        self._previous_counter: int | None = None
        self._previous_samples = 0
        self._packet_ms = 0  # T of the current connection, integer ms since its first packet
        self._epoch_s = 0.0  # where the current connection's timeline starts on the joined timeline
        self._last_time_s: float | None = None
        self._last_host_s: float | None = None
        self._reconnect_pending = False
        self._host_minus_device_s: float | None = None

    def set_calibration(self, calibration: DeviceCalibration) -> None:
        self.calibration = calibration
        self._converter = Converter(calibration)

    @property
    def converter(self) -> Converter | None:
        return self._converter

    @property
    def last_time_s(self) -> float | None:
        """Time of the last sample delivered, s (None before the first)."""
        return self._last_time_s

    def mark_reconnect(self) -> None:
        """The device was replugged: its counter restarts; join its timeline to the old one."""
        self._reconnect_pending = True
        self._previous_counter = None

    def _reject(self, reason: str) -> None:
        self.counters["bad_packets"] += 1
        self.last_reject = reason
        # bounded: arbitrary garbage must not grow memory without end
        key = reason if reason in self.rejects or len(self.rejects) < 64 else "other problems"
        self.rejects[key] += 1

    def feed(self, packet, host_time_s: float | None = None) -> SampleBlock | None:
        """Decode one packet received at ``host_time_s`` (host clock, s). Returns samples or None."""
        return self.feed_many([packet], [host_time_s])

    def feed_many(self, packets, host_times_s=None) -> SampleBlock | None:
        """Decode packets in arrival order; one block for all their samples (None when there are none)."""
        if host_times_s is None:
            host_times_s = [None] * len(packets)
        times: list[float] = []
        raws: list[np.ndarray] = []
        flags: list[np.ndarray] = []
        for packet, host_time_s in zip(packets, host_times_s):
            try:
                packet = bytes(packet)
            except (TypeError, ValueError):
                self._reject("packet is not bytes")
                continue
            if not packet:
                self._reject("empty packet")
                continue
            if packet[0] == CALIBRATION_PACKET_TYPE:
                calibration, problem = parse_calibration_packet(packet, self.neg_gain)
                if calibration is None:
                    self._reject(problem)
                else:
                    self.counters["packets"] += 1
                    self.calibration_packets += 1
                    self.set_calibration(calibration)
                continue
            parsed, problem = parse_data_packet(packet)
            if parsed is None:
                self._reject(problem)
                continue
            if self._converter is None:  # the vendor library ignores data until it has calibration
                self.ignored_before_calibration += 1
                continue
            self.counters["packets"] += 1
            self._advance_clock(parsed, host_time_s)
            n = parsed.n_samples
            if n:
                start = self._epoch_s + self._packet_ms / 1000.0
                for i in range(n):
                    t = start + (i + 1) * SAMPLE_INTERVAL_MS / 1000.0
                    if self._last_time_s is not None and t < self._last_time_s:
                        t = self._last_time_s
                    self._last_time_s = t
                    times.append(t)
                raws.append(parsed.raw)
                flags.append(parsed.compass_valid)
            self._previous_samples = n
        if not times:
            return None
        return self._to_block(np.array(times), np.concatenate(raws), np.concatenate(flags))

    def _advance_clock(self, parsed: RawDataPacket, host_time_s: float | None) -> None:
        counter = parsed.counter_ms
        if self._previous_counter is None:
            if self._reconnect_pending and self._last_time_s is not None:
                # Join: the new counter starts from scratch; continue where the old timeline ended,
                # plus the host time spent unplugged (beyond one packet interval), never backwards.
                gap_s = 0.0
                if host_time_s is not None and self._last_host_s is not None:
                    gap_s = max(0.0, host_time_s - self._last_host_s - PACKET_INTERVAL_MS / 1000.0)
                self._epoch_s = self._last_time_s + round(gap_s, 3)
                self._host_minus_device_s = None
            self._reconnect_pending = False
            self._packet_ms = 0
        else:
            delta = (counter - self._previous_counter) & 0xFFFF
            expected = SAMPLE_INTERVAL_MS * self._previous_samples
            if delta > expected:
                self.counters["counter_gaps"] += 1
                self.counters["lost_samples"] += (delta - expected) // SAMPLE_INTERVAL_MS
            self._packet_ms += delta
        self._previous_counter = counter
        if host_time_s is not None:
            device_s = self._epoch_s + self._packet_ms / 1000.0
            lag = host_time_s - device_s
            if self._host_minus_device_s is None or lag < self._host_minus_device_s:
                self._host_minus_device_s = lag
            elif lag - self._host_minus_device_s > self.LATE_THRESHOLD_S:
                self.counters["late_packets"] += 1
            self._last_host_s = host_time_s

    def _to_block(self, time_s, raw, compass_flag) -> SampleBlock:
        readings = self._converter.to_physical(raw)
        mag = readings.mag_gauss
        mag[~compass_flag] = np.nan
        mag_valid = compass_flag & ~readings.mag_saturated
        saturated = (
            readings.acc_saturated
            | readings.gyro_saturated
            | (compass_flag & readings.mag_saturated)
        )
        self.counters["compass_dropouts"] += int(np.count_nonzero(~compass_flag))
        self.counters["saturated"] += int(np.count_nonzero(saturated))
        return SampleBlock(
            time_s=time_s,
            acc_g=readings.acc_g,
            gyro_dps=readings.gyro_dps,
            mag_gauss=mag,
            acc_valid=~readings.acc_saturated,
            gyro_valid=~readings.gyro_saturated,
            mag_valid=mag_valid,
        )
