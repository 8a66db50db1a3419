"""Gyro offsets, stillness refusal and drift on simulated still captures (truth from the simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.core.calibration.gyro import calibrate_gyro, check_stillness
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import ErrorModel, Simulator, simulate


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_offsets_from_10_s_still_within_0_005_dps(seed):
    sim = Simulator("rest", seed=seed, sample_interval_ms=4.0, errors=ErrorModel())
    result = calibrate_gyro(sim.generate(0.0, 10.0))
    assert result.accepted, result.reason
    truth = np.asarray(sim.errors.gyro_bias_dps)
    assert np.all(np.abs(np.array(result.offsets_dps) - truth) < 0.005)
    assert np.all(np.array(result.noise_dps) == pytest.approx(0.095, rel=0.1))
    assert np.all(np.array(result.offsets_sigma_dps) < 0.004)
    assert result.drift_dps_per_s is None  # 10 s is too short for a drift


def test_drift_from_10_min_still():
    slope = np.array([8e-5, -5e-5, 2e-5])  # °/s per s
    sim = Simulator(
        "rest",
        seed=4,
        sample_interval_ms=4.0,
        errors=ErrorModel(gyro_drift_dps_per_s2=tuple(slope)),
    )
    block = sim.generate(0.0, 600.0)
    assert len(block) >= 149_999 and block.duration_s > 599.9  # 10 min at 4 ms
    result = calibrate_gyro(block)
    assert result.accepted, result.reason
    assert np.all(np.abs(np.array(result.drift_dps_per_s) - slope) < 1e-5)
    # the angle drift rate at rest (the report's "0.04–0.06 °/s") = mean bias over the capture
    truth_mean_bias = np.asarray(sim.errors.gyro_bias_dps) + slope * 300.0
    assert np.all(np.abs(np.array(result.angle_drift_dps) - truth_mean_bias) < 0.005)
    # bias at the end of the capture, from the line, also within 0.005 °/s
    end = np.array(result.offsets_dps) + np.array(result.drift_dps_per_s) * 300.0
    assert np.all(np.abs(end - (np.asarray(sim.errors.gyro_bias_dps) + slope * 600.0)) < 0.005)


def test_moving_capture_is_refused_and_says_why():
    result = calibrate_gyro(simulate("rotate", 10.0, seed=1))
    assert not result.accepted
    assert result.reason.startswith("not still") and "°/s" in result.reason


def test_accelerometer_catches_a_push_without_rotation():
    n = 2500
    t = np.arange(n) * 0.004
    rng = np.random.default_rng(0)
    acc = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(0, 3e-4, (n, 3))
    gyro = rng.normal(0, 0.095, (n, 3)) + 0.05
    assert check_stillness(SampleBlock(time_s=t, acc_g=acc, gyro_dps=gyro)).still
    lifted = acc.copy()
    lifted[1200:1300, 2] += 0.05  # lifted: 50 mg along gravity for 0.4 s
    report = check_stillness(SampleBlock(time_s=t, acc_g=lifted, gyro_dps=gyro))
    assert (
        not report.still
        and "accelerometer norm" in report.reason
        and 4.5 < report.first_motion_s < 5.3
    )
    pushed = acc.copy()
    pushed[1200:1300, 0] += 0.05  # slid sideways: the norm hardly changes, the direction does
    report = check_stillness(SampleBlock(time_s=t, acc_g=pushed, gyro_dps=gyro))
    assert not report.still and "tilted" in report.reason and 4.5 < report.first_motion_s < 5.3


def test_too_short_capture_is_refused():
    sim = Simulator("rest", seed=1, sample_interval_ms=4.0, errors=ErrorModel())
    result = calibrate_gyro(sim.generate(0.0, 1.0))
    assert not result.accepted and "too short" in result.reason


def test_still_stretches_of_a_log_are_where_it_holds_still():
    from imuscope.core.calibration.gyro import still_stretches

    rest = simulate("rest", 6.0, seed=5)
    turn = simulate("rotate", 10.0, seed=5)
    turn.time_s = turn.time_s + rest.time_s[-1] + 0.004
    later = simulate("rest", 8.0, seed=6)
    later.time_s = later.time_s + turn.time_s[-1] + 0.004
    stretches = still_stretches(SampleBlock.concat([rest, turn, later]))
    assert len(stretches) == 2
    (a0, a1), (b0, b1) = stretches  # longest first
    assert 15.5 <= a0 < 17.0 and a1 > 23.5  # the 8 s rest after the turns
    assert b0 < 0.1 and 5.0 < b1 <= 6.1  # the first 6 s
    for start, stop in stretches:  # each stretch calibrates
        assert calibrate_gyro(
            SampleBlock.concat([rest, turn, later]).slice_time(start, stop)
        ).accepted
    assert still_stretches(simulate("rotate", 10.0, seed=5)) == []
