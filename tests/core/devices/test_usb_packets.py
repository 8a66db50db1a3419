"""The 1056's bytes: calibration packet, data packets, conversion formulas, timeline, bad bytes.

Oracles: bytes and expected values written out by hand from the spec (phidget1056-usb.md §2),
a per-axis scalar transcription of the library formulas, and the simulator's readings.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imuscope.core.devices.usb.calibration_packet import (
    DeviceCalibration,
    encode_calibration_packet,
    parse_calibration_packet,
    typical_calibration,
)
from imuscope.core.devices.usb.packets import (
    Converter,
    StreamDecoder,
    build_data_packet,
    parse_data_packet,
)

IDENTITY = DeviceCalibration()


def _axis_block(gain1: int, gain2: int, offset: int, f1: int, f2: int) -> bytes:
    return bytes(
        [
            gain1 >> 4,
            ((gain1 & 0xF) << 4) | (gain2 >> 8),
            gain2 & 0xFF,
            (offset >> 8) & 0xFF,
            offset & 0xFF,
            f1,
            f2,
        ]
    )


def _hand_made_calibration_packet(gyro_gain1: int, gyro_gain2: int) -> bytes:
    packet = bytearray(61)
    packet[0] = 0x80
    # accel x: gain1 0x800 → 1.0, gain2 0x400 → 0.9, offset 0x8000 → 32768/65535 − 0.5, f1 128 → 0, f2 0 → −0.1
    packet[1:8] = _axis_block(0x800, 0x400, 0x8000, 128, 0)
    packet[8:15] = _axis_block(0x000, 0xFFF, 0x0000, 255, 128)  # accel y
    packet[15:22] = _axis_block(0x800, 0x800, 0xFFFF, 128, 128)  # accel z
    packet[22:29] = _axis_block(gyro_gain1, gyro_gain2, 0xFFCE, 128, 0)  # gyro x, offset −50 counts
    packet[29:36] = _axis_block(0x800, 0x800, 0x0064, 128, 255)  # gyro y, offset +100
    packet[36:43] = _axis_block(0x800, 0x800, 0x0000, 128, 128)  # gyro z
    packet[43:49] = b"\xde\xad\xbe\xef\x00\x01"  # unused by the library
    packet[49:61] = struct.pack(">hHhHhH", -120, 4965, 300, 5000, 0, 2500)
    return bytes(packet)


# --- calibration packet ---------------------------------------------------------------------------


def test_calibration_packet_original_firmware_decodes_as_the_spec_says():
    calibration, problem = parse_calibration_packet(
        _hand_made_calibration_packet(0x800, 0x000), neg_gain=False
    )
    assert problem is None
    assert calibration.accel_gain_pos == pytest.approx((1.0, 0.8, 1.0))
    assert calibration.accel_gain_neg == pytest.approx((0.9, 0.8 + 4095 / 10240, 1.0))
    assert calibration.accel_offset_g == pytest.approx((32768 / 65535 - 0.5, -0.5, 0.5))
    assert calibration.accel_factor1 == pytest.approx((0.0, 255 / 1280 - 0.1, 0.0))
    assert calibration.accel_factor2 == pytest.approx((-0.1, 0.0, 0.0))
    assert calibration.gyro_gain_pos == pytest.approx((1.0, 1.0, 1.0))
    assert calibration.gyro_gain_neg == pytest.approx((0.8, 1.0, 1.0))  # unsigned: 0 → 0.8
    assert calibration.gyro_offset_counts == (-50, 100, 0)
    assert calibration.gyro_factor2 == pytest.approx((-0.05, 255 / 2560 - 0.05, 0.0))
    assert calibration.compass_offset_counts == (-120, 300, 0)
    assert calibration.compass_gain_counts_per_gauss == (4965, 5000, 2500)


def test_calibration_packet_neg_gain_firmware_has_signed_gyro_gains():
    # 0x800 is −2048 as signed 12 bits → −2048/10240 − 0.9 = −1.1; 0x001 → 1/10240 + 0.9; 0 → −0.9
    packet = _hand_made_calibration_packet(0x800, 0x001)
    calibration, _ = parse_calibration_packet(packet, neg_gain=True)
    assert calibration.gyro_gain_pos[0] == pytest.approx(-1.1)
    assert calibration.gyro_gain_neg[0] == pytest.approx(0.9 + 1 / 10240)
    assert calibration.accel_gain_pos == pytest.approx((1.0, 0.8, 1.0))  # accel gains stay unsigned
    zero = parse_calibration_packet(_hand_made_calibration_packet(0x000, 0x7FF), neg_gain=True)[0]
    assert zero.gyro_gain_pos[0] == pytest.approx(-0.9)
    assert zero.gyro_gain_neg[0] == pytest.approx(2047 / 10240 + 0.9)


@pytest.mark.parametrize("neg_gain", [False, True])
def test_calibration_packet_encoder_is_the_inverse_of_the_parser(neg_gain):
    for seed in range(5):
        calibration = typical_calibration(seed, neg_gain)
        packet = encode_calibration_packet(calibration, neg_gain)
        assert len(packet) == 61 and packet[0] == 0x80
        back, problem = parse_calibration_packet(packet, neg_gain)
        assert problem is None
        for name, values in calibration.as_dict().items():
            assert back.as_dict()[name] == pytest.approx(values, abs=1e-12), name
    assert any(g < 0 for g in typical_calibration(0, True).gyro_gain_pos)


def test_short_or_wrong_calibration_packet_is_rejected_not_raised():
    assert parse_calibration_packet(b"\x80" + bytes(30))[0] is None
    assert "61" in parse_calibration_packet(b"\x80" + bytes(30))[1]
    assert parse_calibration_packet(b"\x00" * 61)[0] is None


# --- conversion formulas ------------------------------------------------------------------------


def _scalar_reference(raw, c: DeviceCalibration):
    """The spec's §2.2 equations, written out axis by axis (independent of the vectorised code)."""
    ax, ay, az, gx, gy, gz, mx, my, mz = [float(v) for v in raw]
    a = [(ax - 32767) / 4369.0, -(ay - 32767) / 4369.0, (az - 32767) / 4369.0]
    u = [a[k] - c.accel_offset_g[k] for k in range(3)]
    g1, g2, f1, f2 = c.accel_gain_pos, c.accel_gain_neg, c.accel_factor1, c.accel_factor2
    acc = [
        u[0] * (g1[0] if u[0] > 0 else g2[0]) + u[1] * f1[0] + u[2] * f2[0],
        u[1] * (g1[1] if u[1] > 0 else g2[1]) + u[0] * f1[1] + u[2] * f2[1],
        u[2] * (g1[2] if u[2] > 0 else g2[2]) + u[0] * f1[2] + u[1] * f2[2],
    ]
    v = [
        (-(gx - 24427) + c.gyro_offset_counts[0]) / 49.6477,
        ((gy - 24427) + c.gyro_offset_counts[1]) / 49.6477,
        (-(gz - 24427) + c.gyro_offset_counts[2]) / 49.6477,
    ]
    G = [
        c.gyro_gain_pos[k] if v[k] * c.gyro_gain_pos[k] > 0 else c.gyro_gain_neg[k]
        for k in range(3)
    ]
    f1, f2 = c.gyro_factor1, c.gyro_factor2
    gyro = [
        v[0] * G[0] - v[1] * f1[0] - v[2] * f2[0],
        v[1] * G[1] - v[0] * f1[1] - v[2] * f2[1],
        v[2] * G[2] - v[0] * f1[2] - v[1] * f2[2],
    ]
    mag = [
        -(m - 32767 - c.compass_offset_counts[k]) / c.compass_gain_counts_per_gauss[k]
        for k, m in enumerate((mx, my, mz))
    ]
    return acc, gyro, mag


@pytest.mark.parametrize("neg_gain", [False, True])
def test_conversion_matches_the_library_formulas_axis_by_axis(neg_gain):
    calibration = typical_calibration(7, neg_gain)
    converter = Converter(calibration)
    rng = np.random.default_rng(3)
    raw = np.column_stack(
        [
            rng.integers(32767 - 20000, 32767 + 20000, (400, 3)),
            rng.integers(24427 - 18000, 24427 + 18000, (400, 3)),
            rng.integers(32767 - 18000, 32767 + 18000, (400, 3)),
        ]
    )
    readings = converter.to_physical(raw)
    for i in range(len(raw)):
        acc, gyro, mag = _scalar_reference(raw[i], calibration)
        assert readings.acc_g[i] == pytest.approx(acc, abs=1e-12)
        assert readings.gyro_dps[i] == pytest.approx(gyro, abs=1e-12)
        assert readings.mag_gauss[i] == pytest.approx(mag, abs=1e-12)
    assert not readings.acc_saturated.any() and not readings.gyro_saturated.any()


def test_axis_signs_on_an_uncalibrated_device():
    one_g = 4369
    raw = [
        [
            32767 + one_g,
            32767 + one_g,
            32767 + one_g,
            24427 + 993,
            24427 + 993,
            24427 + 993,
            32767 + 4965,
            32767 + 4965,
            32767 - 4965,
        ]
    ]
    readings = Converter(IDENTITY).to_physical(raw)
    assert readings.acc_g[0] == pytest.approx([1.0, -1.0, 1.0])  # y inverted
    assert readings.gyro_dps[0] == pytest.approx([-20.0, 20.0, -20.0], abs=0.01)  # x and z inverted
    assert readings.mag_gauss[0] == pytest.approx([-1.0, -1.0, 1.0])  # all inverted


def test_saturation_clamps_and_marks_invalid():
    converter = Converter(IDENTITY)
    raw = np.array(
        [
            [32767 + 6 * 4369, 32767, 32767, 24427, 24427, 24427, 32767, 32767, 32767],  # 6 g on x
            [
                32767,
                32767,
                32767,
                24427 - 21000,
                24427,
                24427,
                32767,
                32767,
                32767,
            ],  # +423 °/s on x
            [
                32767,
                32767,
                32767,
                24427,
                24427,
                24427,
                1000,
                32767,
                32767,
            ],  # compass x below its window
            [
                32767,
                32767,
                32767,
                24427,
                24427,
                24427,
                32767 - int(4.3 * 4965),
                32767,
                32767,
            ],  # +4.3 G
            [32767] * 3 + [24427] * 3 + [32767] * 3,
        ]
    )
    r = converter.to_physical(raw)
    assert r.acc_g[0, 0] == pytest.approx(5.1) and r.acc_saturated.tolist() == [
        True,
        False,
        False,
        False,
        False,
    ]
    assert r.gyro_dps[1, 0] == pytest.approx(400.1) and r.gyro_saturated.tolist() == [
        False,
        True,
        False,
        False,
        False,
    ]
    assert r.mag_gauss[2, 0] == pytest.approx(4.1) and r.mag_gauss[3, 0] == pytest.approx(4.1)
    assert r.mag_saturated.tolist() == [False, False, True, True, False]


def test_implausible_device_compass_calibration_reports_saturation():
    bad = DeviceCalibration(compass_gain_counts_per_gauss=(100, 4965, 4965))
    r = Converter(bad).to_physical([[32767] * 3 + [24427] * 3 + [32767 + 100, 32767, 32767]])
    assert r.mag_saturated[0] and abs(r.mag_gauss[0, 0]) == pytest.approx(4.1)


@pytest.mark.parametrize("neg_gain", [False, True])
def test_decode_of_encode_reproduces_the_simulator_within_one_count(neg_gain):
    from imuscope.core.simulator import ErrorModel, simulate

    block = simulate(
        "figure8",
        duration_s=4.0,
        seed=2,
        errors=ErrorModel(compass_dropouts=False, saturation=False),
    )
    converter = Converter(typical_calibration(11, neg_gain))
    raw = converter.to_counts(block.acc_g, block.gyro_dps, block.mag_gauss)
    back = converter.to_physical(raw)
    acc_count, gyro_count, mag_count = converter.count_size()
    assert np.abs(back.acc_g - block.acc_g).max() <= acc_count
    assert np.abs(back.gyro_dps - block.gyro_dps).max() <= gyro_count
    assert np.abs(back.mag_gauss - block.mag_gauss).max() <= mag_count
    # and encoding what was decoded gives the same counts again (a fixed point)
    assert np.array_equal(converter.to_counts(back.acc_g, back.gyro_dps, back.mag_gauss), raw)


# --- data packets and the timeline ----------------------------------------------------------------


def _packet(counter, n, compass=(True, True, True)):
    raw = np.tile([32767 + 4369, 32767, 32767, 24427, 24427, 24427, 32767, 32767, 32767], (n, 1))
    return build_data_packet(counter, raw, compass[:n])


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_data_packet_with_0_to_3_samples(n):
    packet = _packet(100, n)
    assert len(packet) == 61 and packet[1] & 0x1F == 9 * n
    parsed, problem = parse_data_packet(packet)
    assert problem is None and parsed.n_samples == n and parsed.counter_ms == 100
    decoder = StreamDecoder(IDENTITY)
    block = decoder.feed(packet, 0.0)
    if n == 0:
        assert block is None
    else:
        assert np.allclose(block.time_s, [0.004 * (i + 1) for i in range(n)])
        assert np.allclose(block.acc_g, [[1.0, 0.0, 0.0]] * n)
    assert decoder.counters["packets"] == 1 and decoder.counters["bad_packets"] == 0


def test_samples_per_packet_mixed_keep_a_4ms_timeline():
    decoder = StreamDecoder(IDENTITY)
    counter, times = 5000, []
    for n in [2, 1, 3, 0, 2, 3, 1]:
        block = decoder.feed(_packet(counter, n), None)
        counter += 4 * n
        if block is not None:
            times.extend(block.time_s)
    assert np.allclose(np.diff(times), 0.004) and times[0] == pytest.approx(0.004)
    assert decoder.counters["counter_gaps"] == 0 and decoder.counters["lost_samples"] == 0


def test_counter_wrap_keeps_time_increasing():
    decoder = StreamDecoder(IDENTITY)
    counter, times = 65536 - 40, []
    for _ in range(20):  # crosses 65535 → 0
        times.extend(decoder.feed(_packet(counter & 0xFFFF, 2), None).time_s)
        counter += 8
    assert np.allclose(np.diff(times), 0.004)
    assert decoder.counters["counter_gaps"] == 0


def test_counter_gap_counts_lost_samples():
    decoder = StreamDecoder(IDENTITY)
    decoder.feed(_packet(0, 2))
    block = decoder.feed(_packet(24, 2))  # packets at 8 and 16 never arrived: 4 samples lost
    assert block.time_s.tolist() == pytest.approx([0.028, 0.032])
    assert decoder.counters["counter_gaps"] == 1 and decoder.counters["lost_samples"] == 4


def test_compass_dropout_flags_make_missing_values():
    decoder = StreamDecoder(IDENTITY)
    block = decoder.feed(_packet(0, 3, compass=(True, False, True)))
    assert block.mag_valid.tolist() == [True, False, True]
    assert np.isnan(block.mag_gauss[1]).all() and np.isfinite(block.mag_gauss[[0, 2]]).all()
    assert decoder.counters["compass_dropouts"] == 1


def test_data_before_calibration_is_ignored_then_used():
    decoder = StreamDecoder()
    assert decoder.feed(_packet(0, 2)) is None and decoder.ignored_before_calibration == 1
    decoder.feed(encode_calibration_packet(IDENTITY))
    assert len(decoder.feed(_packet(8, 2))) == 2


def test_replug_joins_the_timeline_without_going_back():
    decoder = StreamDecoder(IDENTITY)
    old = []
    for k in range(5):
        old.extend(decoder.feed(_packet(30000 + 8 * k, 2), 100.0 + 0.008 * k).time_s)
    decoder.mark_reconnect()
    new = []
    for k in range(5):  # the replugged device's counter starts again at 0, 2 s later
        new.extend(decoder.feed(_packet(8 * k, 2), 102.04 + 0.008 * k).time_s)
    assert new[0] > old[-1] and np.allclose(np.diff(new), 0.004)
    assert new[0] - old[-1] == pytest.approx(2.0 + 0.004, abs=1e-6)  # host gap kept on the timeline


def test_bad_packets_are_counted_with_reasons():
    decoder = StreamDecoder(IDENTITY)
    for packet in [
        b"",
        b"\x00\x09",
        b"\x42" + bytes(60),
        b"\x00\x0a" + bytes(59),
        b"\x00\x1b" + bytes(20),
    ]:
        assert decoder.feed(packet) is None
    assert decoder.counters["bad_packets"] == 5 and decoder.counters["packets"] == 0
    assert sum(decoder.rejects.values()) == 5
    assert any("0x42" in reason for reason in decoder.rejects)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(min_size=0, max_size=70), min_size=1, max_size=20))
def test_decoder_never_raises_on_arbitrary_bytes_and_counts_rejects(packets):
    decoder = StreamDecoder(typical_calibration(0))
    decoder.feed_many(packets, [float(i) for i in range(len(packets))])
    accepted, rejected = decoder.counters["packets"], decoder.counters["bad_packets"]
    assert accepted + rejected == len(packets)
    expected_rejects = sum(
        1
        for p in packets
        if parse_data_packet(p)[0] is None and parse_calibration_packet(p)[0] is None
    )
    assert rejected == expected_rejects
    assert sum(decoder.rejects.values()) == rejected
