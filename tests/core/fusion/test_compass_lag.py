"""``smooth`` takes the compass's delay out before fusing: measured on the recording (or the
profile's calibration), the readings put back in step with the gyro, and a better attitude for it.

The simulator delays its compass like the 1056 (12 ms = 3 samples at 4 ms); BROAD's IMU delays it
by ~3.2 samples in every shared trial (found with the motion capture as the oracle: the field
seen through the reference attitude is steadiest with the compass read ~3–4 samples later).
"""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.core.frames import quat_angle_deg
from imuscope.core.fusion import get_engine
from imuscope.core.fusion.compass_lag import measure_compass_lag, undelay_compass
from imuscope.core.fusion.inputs import InputState
from imuscope.core.calibration.apply import apply_profile
from imuscope.core.simulator import Simulator
from imuscope.core.simulator.errors import ErrorModel
from tests.support.data import need


def simulated(delay_ms: float, scenario: str = "mixed", seconds: float = 60.0):
    sim = Simulator(
        scenario, seed=4, sample_interval_ms=4, errors=ErrorModel().with_(compass_delay_ms=delay_ms)
    )
    block = sim.generate(0, seconds)
    e = sim.errors
    profile = {
        "compass": {
            "offset_gauss": e.hard_iron_gauss.tolist(),
            "matrix": np.linalg.inv(e.soft_iron).tolist(),
        },
        "gyro_offsets_dps": e.gyro_bias_dps.tolist(),
    }
    return apply_profile(block, profile)


def rms_error_deg(engine, block) -> float:
    return float(np.sqrt(np.mean(quat_angle_deg(engine.process(block).quat, block.true_quat) ** 2)))


@pytest.mark.parametrize("delay_ms", [0.0, 12.0, 24.0])
def test_the_delay_is_measured_on_the_recording(delay_ms):
    block = simulated(delay_ms, "rotate")
    lag = measure_compass_lag(InputState().prepare(block), 0.004)
    assert lag.source == "measured"
    assert lag.samples == pytest.approx(delay_ms / 4.0, abs=0.35)


def test_a_long_compass_gap_does_not_change_the_measured_delay():
    # an interpolated 4 s gap is a field that does not turn: counted, it read 7.9 samples, not 3
    block = simulated(12.0, seconds=16.0)
    inputs = InputState().prepare(block)
    whole = measure_compass_lag(inputs, 0.004).samples
    inputs.mag_ok[1500:2500] = False
    inputs.mag_gauss[1500:2500] = np.nan
    assert measure_compass_lag(inputs, 0.004).samples == pytest.approx(whole, abs=0.1)
    assert whole == pytest.approx(3.0, abs=0.35)


def test_taking_the_delay_out_makes_the_attitude_better():
    block = simulated(
        12.0, "rotate"
    )  # fast turns, where a delay costs most (measured 0.25° / 0.48°)
    with_lag, without = get_engine("smooth"), get_engine("smooth:compass_lag_auto=off")
    assert rms_error_deg(with_lag, block) < 0.6 * rms_error_deg(without, block)
    assert (
        with_lag.compass_lag.source == "measured"
        and with_lag.compass_lag.samples == pytest.approx(3.0, abs=0.35)
    )
    # set by hand, the same delay gives nearly the same attitude
    by_hand = get_engine("smooth:compass_lag_auto=off,compass_lag_samples=3")
    assert rms_error_deg(by_hand, block) == pytest.approx(rms_error_deg(with_lag, block), abs=0.05)


def test_the_profile_s_calibrated_delay_wins_and_a_still_board_gets_none():
    block = simulated(12.0, seconds=20.0)
    engine = get_engine("smooth", profile={"compass_latency_ms": 8.0})
    engine.process(block)
    assert engine.compass_lag.source == "profile" and engine.compass_lag.samples == pytest.approx(
        2.0
    )
    still = simulated(12.0, "rest", seconds=20.0)
    engine = get_engine("smooth")
    out = engine.process(still)
    assert engine.compass_lag.source == "none" and engine.compass_lag.samples == 0.0
    assert "hardly turned" in engine.compass_lag.reason
    assert np.isfinite(out.quat).all()


def test_undelaying_reads_each_compass_value_later_and_leaves_none_past_the_end():
    block = simulated(0.0, seconds=2.0)[:100]
    inputs = InputState().prepare(block)
    ramp = np.arange(100.0)[:, None] * [1.0, 2.0, -1.0]
    inputs.mag_gauss, inputs.mag_ok = ramp, np.ones(100, bool)
    inputs.mag_ok[50] = False
    out = undelay_compass(inputs, 2.5)
    expected = (np.arange(100.0) + 2.5)[:, None] * [1.0, 2.0, -1.0]
    ok = out.mag_ok
    np.testing.assert_allclose(out.mag_gauss[ok], expected[ok])
    assert (
        not ok[-3:].any() and ok[:-3].sum() == 100 - 3 - 2
    )  # samples 47 and 48 would read sample 50
    assert not ok[47] and not ok[48] and np.isnan(out.mag_gauss[~ok]).all()
    assert undelay_compass(inputs, 0.0) is inputs
    assert len(out) == len(inputs) and out.gyro_dps is inputs.gyro_dps  # only the compass moves


def test_compass_dropouts_are_bridged_as_if_there_were_none():
    # the 1056 drops ~7 compass samples each second; offline VQF given them as missing readings
    # loses most of its heading (measured on this figure-eight: 0.79° RMS, 0.11° without dropouts)
    sim = lambda dropouts: Simulator(
        "figure8",
        seed=4,
        sample_interval_ms=4,  # noqa: E731
        errors=ErrorModel.ideal(
            compass_delay_ms=12.0,
            compass_dropouts=dropouts,
            mag_noise_gauss=1e-3,
            gyro_noise_dps=0.05,
        ),
    ).generate(0, 60)
    holed, whole = sim(True), sim(False)
    assert (~holed.mag_valid).mean() > 0.02
    assert (
        rms_error_deg(get_engine("smooth"), holed)
        < rms_error_deg(get_engine("smooth"), whole) + 0.05
    )
    assert rms_error_deg(get_engine("smooth"), holed) < 0.5 * rms_error_deg(
        get_engine("vqf-offline"), holed
    )
    # a gap longer than 0.1 s is not bridged: those samples are fused without a compass
    from imuscope.core.fusion.compass_lag import bridge_compass_gaps

    inputs = InputState().prepare(holed)
    inputs.mag_ok[1000:1100] = False
    bridged = bridge_compass_gaps(inputs)
    assert not bridged.mag_ok[1000:1100].any() and bridged.mag_ok[:900].all()


def test_smooth_fed_in_blocks_equals_one_batch():
    block = simulated(12.0, seconds=30.0)
    engine = get_engine("smooth")
    parts = [engine.update(block[a : a + 1234]) for a in range(0, len(block), 1234)]
    from imuscope.core.fusion import EngineOutput

    streamed = EngineOutput.concat(parts + [engine.finish()])
    np.testing.assert_array_equal(streamed.quat, get_engine("smooth").process(block).quat)


def test_broad_compass_is_three_samples_late_and_undelaying_it_helps_on_fast_turns():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))
    from bench_orientation_broad import load_trial, score

    trial = load_trial(need("broad/21_undisturbed_fast_combined.mat"))
    engine = get_engine("smooth:tauMag=40")
    with_lag = score(engine.process(trial["block"]).quat, trial["opt_quat"], trial["movement"])[
        "total"
    ]
    assert 3.0 < engine.compass_lag.samples < 3.5
    off = get_engine("smooth:tauMag=40,compass_lag_auto=off").process(trial["block"]).quat
    # measured: 3.17° as the readings come, 1.93° with the delay taken out
    assert with_lag < 0.7 * score(off, trial["opt_quat"], trial["movement"])["total"]
