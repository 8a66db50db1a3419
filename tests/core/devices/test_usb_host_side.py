"""Host-side features of the 1056: data interval averaging, gyro zeroing, compass correction."""

from __future__ import annotations

import time

import numpy as np
import pytest

from imuscope.core.calibration.phidget13 import Phidget13Correction
from imuscope.core.devices.interval import (
    DataIntervalAverager,
    DataIntervalError,
    coerce_interval_ms,
    validate_interval_ms,
)
from imuscope.core.devices.host_corrections import HostCorrections
from imuscope.core.devices.usb.zero_gyro import GyroZeroer
from imuscope.core.errors import CalibrationError
from imuscope.core.samples import SampleBlock


def _stream(n, start_index=0, gyro=None, acc=None, mag=None):
    """n samples at 4 ms; values = sample index unless given (easy means to check by hand)."""
    index = np.arange(start_index, start_index + n, dtype=float)
    column = np.column_stack([index, -index, 2 * index])
    return SampleBlock(
        time_s=(index + 1) * 0.004,
        acc_g=column if acc is None else acc,
        gyro_dps=column if gyro is None else gyro,
        mag_gauss=column.copy() if mag is None else mag,
    )


# --- data interval ------------------------------------------------------------------------------


@pytest.mark.parametrize("value", [4, 8, 16, 248, 1000])
def test_accepted_intervals(value):
    assert validate_interval_ms(value) == value


@pytest.mark.parametrize("value", [0, 2, 5, 6, 12, 1004, 1008, 7.5, "fast"])
def test_refused_intervals_say_what_is_allowed(value):
    with pytest.raises(DataIntervalError, match="4, or 8 to 1000 ms in steps of 8"):
        validate_interval_ms(value)


def test_coercion_like_phidget22():
    assert [coerce_interval_ms(v) for v in (1, 4, 7, 11, 12, 13, 999, 5000)] == [
        4,
        4,
        4,
        8,
        16,
        16,
        1000,
        1000,
    ]


def test_4ms_delivers_every_sample():
    block = _stream(10)
    out = DataIntervalAverager(4).process(block)
    assert len(out) == 10 and np.array_equal(out.acc_g, block.acc_g)


@pytest.mark.parametrize("interval_ms", [8, 16, 40, 1000])
def test_average_of_the_buffered_samples(interval_ms):
    per_event = interval_ms // 4
    averager = DataIntervalAverager(interval_ms)
    out = averager.process(_stream(per_event * 5 + 1))
    assert len(out) == 5
    for e in range(5):
        indices = np.arange(e * per_event, (e + 1) * per_event)
        assert out.acc_g[e] == pytest.approx([indices.mean(), -indices.mean(), 2 * indices.mean()])
        assert out.time_s[e] == pytest.approx(
            (indices[-1] + 1) * 0.004
        )  # stamped at its newest sample


def test_result_does_not_depend_on_how_the_stream_is_cut():
    block = _stream(500)
    whole = DataIntervalAverager(24).process(block)
    pieces = DataIntervalAverager(24)
    cut = SampleBlock.concat(
        [
            pieces.process(block.take(slice(a, b)))
            for a, b in [(0, 1), (1, 7), (7, 100), (100, 101), (101, 500)]
        ]
    )
    assert np.array_equal(whole.time_s, cut.time_s) and np.array_equal(whole.gyro_dps, cut.gyro_dps)


def test_missing_compass_left_out_of_the_average():
    mag = np.array(
        [[1.0, 1.0, 1.0], [np.nan] * 3, [3.0, 3.0, 3.0], [np.nan] * 3, [np.nan] * 3, [np.nan] * 3]
    )
    out = DataIntervalAverager(8).process(_stream(6, mag=mag))
    # event 0 averages samples 0–1 (only sample 0 known), event 1 samples 2–3, event 2 none known
    assert out.mag_gauss[0] == pytest.approx([1.0] * 3) and out.mag_gauss[1] == pytest.approx(
        [3.0] * 3
    )
    assert out.mag_valid.tolist() == [True, True, False]
    assert np.isnan(out.mag_gauss[2]).all()


def test_the_simulator_takes_the_intervals_a_1056_takes():
    from imuscope.core.devices import open_device

    with open_device("sim://?scenario=rest&duration_s=1") as device:
        device.set_data_interval_ms(24)
        assert device.info.data_interval_ms == 24.0
        with pytest.raises(DataIntervalError, match="steps of 8"):
            device.set_data_interval_ms(10)
        assert device.info.data_interval_ms == 24.0
        assert len(device.read(0.1)) > 1  # the samples stay raw: consumers group them


def test_zero_status_says_zeroing_from_the_request_on():
    corrections = HostCorrections()
    corrections.zeroer.status, corrections.zeroer.reason = (
        "refused",
        "gyro zeroing refused: it moved",
    )
    corrections.request_zero_gyro()
    assert corrections.zero_status() == ("zeroing", "")  # not the previous attempt's outcome
    corrections.apply_pending()
    assert corrections.zero_status() == ("zeroing", "")


def test_waiting_for_a_setting_ends_only_once_it_is_in_force():
    import threading

    seen = []
    corrections = HostCorrections(
        on_setting=lambda kind, value: (time.sleep(0.05), seen.append(kind))
    )
    assert corrections.wait_settled(0.0)  # nothing requested
    corrections.request_gyro_offsets([0.5, 0.0, 0.0])
    assert not corrections.wait_settled(0.05)  # requested, no read yet
    device_thread = threading.Thread(target=corrections.apply_pending)
    device_thread.start()
    assert corrections.wait_settled(2.0)
    assert seen == ["gyro_offsets"]  # the device info was updated before the wait ended
    assert corrections.as_dict()["gyro_offsets_dps"] == [0.5, 0.0, 0.0]
    device_thread.join()


def test_missing_compass_mean_of_known_values_only():
    mag = np.array([[1.0] * 3, [np.nan] * 3, [3.0] * 3, [np.nan] * 3])
    out = DataIntervalAverager(16).process(_stream(4, mag=mag))
    assert out.mag_gauss[0] == pytest.approx([2.0, 2.0, 2.0]) and out.mag_valid[0]


def test_averages_rounded_to_5_decimals():
    acc = np.array([[1.0, 0, 0], [1.0000001, 0, 0]])
    out = DataIntervalAverager(8).process(_stream(2, acc=acc))
    assert out.acc_g[0, 0] == 1.0


def test_saturated_sample_marks_the_event_invalid():
    block = _stream(4)
    block.acc_valid[1] = False
    out = DataIntervalAverager(8).process(block)
    assert out.acc_valid.tolist() == [False, True]


# --- gyro zeroing -----------------------------------------------------------------------------


def _still(seconds, bias=(0.3, -0.2, 0.1), noise=0.095, seed=0, start_index=0):
    rng = np.random.default_rng(seed)
    n = int(seconds / 0.004)
    gyro = np.asarray(bias) + rng.normal(0, noise, (n, 3))
    acc = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(0, 3e-4, (n, 3))
    return _stream(n, start_index, gyro=gyro, acc=acc, mag=np.tile([0.2, 0.0, -0.4], (n, 1)))


def test_zeroing_a_still_device_replaces_the_offsets_and_reports_zero_meanwhile():
    results = []
    zeroer = GyroZeroer(
        offsets_dps=(5.0, 5.0, 5.0), on_finished=lambda ok, msg: results.append((ok, msg))
    )
    assert zeroer.start() and not zeroer.start()  # a second call while zeroing does nothing
    data = _still(3.0)
    out = SampleBlock.concat(
        [zeroer.process(data.take(slice(a, a + 25))) for a in range(0, len(data), 25)]
    )
    done = int(
        np.searchsorted(data.time_s, data.time_s[0] + 2.0 - 1e-9)
    )  # first sample ≥ 2 s after the mark
    assert np.all(out.gyro_dps[: done + 1] == 0.0)
    window = data.gyro_dps[: done + 1].mean(axis=0)
    assert zeroer.offsets_dps == pytest.approx(window)  # replaced, not added to the old 5 °/s
    assert zeroer.offsets_dps == pytest.approx([0.3, -0.2, 0.1], abs=0.02)
    assert out.gyro_dps[done + 1 :] == pytest.approx(data.gyro_dps[done + 1 :] - window)
    assert results and results[0][0] and zeroer.status == "done"


def test_zeroing_refused_when_the_device_moved_and_old_offsets_kept():
    results = []
    zeroer = GyroZeroer(
        offsets_dps=(0.1, 0.2, 0.3), on_finished=lambda ok, msg: results.append((ok, msg))
    )
    data = _still(2.5)
    data.gyro_dps[200:260, 2] += 40.0  # a turn of ~10° in the middle of the window
    zeroer.start()
    out = zeroer.process(data)
    assert (
        zeroer.status == "refused"
        and "moved" in zeroer.reason
        and "old offsets are kept" in zeroer.reason
    )
    assert zeroer.offsets_dps == pytest.approx([0.1, 0.2, 0.3])
    assert not results[0][0]
    tail = out.gyro_dps[-10:]
    assert tail == pytest.approx(data.gyro_dps[-10:] - [0.1, 0.2, 0.3])


def test_zeroing_refused_when_shaken_without_rotation():
    zeroer = GyroZeroer()
    data = _still(2.2)
    data.acc_g[::2, 0] += 0.1
    zeroer.start()
    zeroer.process(data)
    assert zeroer.status == "refused" and "acceleration" in zeroer.reason


# --- compass correction -------------------------------------------------------------------------

PARAMS = [0.52, 0.01, -0.02, 0.03, 1.9, 2.1, 2.0, 0.02, -0.01, 0.015, 0.005, -0.02, 0.01]


def test_correction_matches_the_vendor_formula_written_out():
    correction = Phidget13Correction.from_phidget13(PARAMS)
    mf, o0, o1, o2, g0, g1, g2, t0, t1, t2, t3, t4, t5 = PARAMS
    rng = np.random.default_rng(5)
    field = rng.uniform(-0.6, 0.6, (50, 3))
    out = correction.apply(field)
    for (x, y, z), corrected in zip(field, out):
        expected = [
            mf * (g0 * (x - o0) + t0 * (y - o1) + t1 * (z - o2)),
            mf * (t2 * (x - o0) + g1 * (y - o1) + t3 * (z - o2)),
            mf * (t4 * (x - o0) + t5 * (y - o1) + g2 * (z - o2)),
        ]
        assert corrected == pytest.approx(expected, abs=1e-12)


def test_correction_leaves_missing_and_invalid_samples_alone():
    correction = Phidget13Correction.from_phidget13(PARAMS)
    field = np.array([[0.1, 0.2, 0.3], [np.nan] * 3, [4.1, 0.0, 0.0]])
    out = correction.apply(field, valid=[True, False, False])
    assert np.isnan(out[1]).all() and out[2] == pytest.approx([4.1, 0, 0])


def test_reset_is_the_identity_and_dict_round_trip():
    identity = Phidget13Correction.identity()
    field = np.array([[0.1, -0.2, 0.3]])
    assert np.array_equal(identity.apply(field), field)
    assert identity.as_phidget13() == {
        "magField": 1.0,
        "offset0": 0.0,
        "offset1": 0.0,
        "offset2": 0.0,
        "gain0": 1.0,
        "gain1": 1.0,
        "gain2": 1.0,
        "T0": 0.0,
        "T1": 0.0,
        "T2": 0.0,
        "T3": 0.0,
        "T4": 0.0,
        "T5": 0.0,
    }
    correction = Phidget13Correction.from_phidget13(PARAMS)
    assert Phidget13Correction.from_phidget13(correction.as_phidget13()) == correction
    again = Phidget13Correction.from_matrix(
        correction.matrix, correction.offset_gauss, correction.mag_field
    )
    assert np.allclose(again.apply(field), correction.apply(field))


@pytest.mark.parametrize(
    "index, value, name",
    [
        (0, 0.05, "magField"),
        (0, 1001, "magField"),
        (1, 5.5, "offset0"),
        (3, -6, "offset2"),
        (5, -0.1, "gain1"),
        (6, 15.5, "gain2"),
        (7, 5.1, "T0"),
        (12, -5.01, "T5"),
    ],
)
def test_vendor_ranges_refuse_with_the_reason(index, value, name):
    params = list(PARAMS)
    params[index] = value
    with pytest.raises(CalibrationError, match=rf"{name} = .* outside the allowed range"):
        Phidget13Correction.from_phidget13(params)


def test_range_edges_are_accepted():
    Phidget13Correction.from_phidget13([0.1, 5, -5, 0, 15, 0.001, 1, 5, -5, 0, 0, 0, 0])
    Phidget13Correction.from_phidget13([1000, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0])


def test_non_invertible_matrix_refused():
    with pytest.raises(CalibrationError, match="not invertible"):
        Phidget13Correction.from_phidget13(
            [0.5, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0]
        )  # gain2 = 0: z collapses
    with pytest.raises(CalibrationError, match="13 numbers"):
        Phidget13Correction.from_phidget13(PARAMS[:12])
