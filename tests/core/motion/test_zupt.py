"""The stationary detector per phase of the simulator's foot-mounted walk, and its parameters."""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.core.simulator import Simulator
from imuscope.core.motion.zupt import (
    CausalZupt,
    StationaryDetector,
    ZuptParams,
    detector_ratios,
    offline_zupt_velocity,
    quiet_samples,
)


def walk():
    return Simulator("walk", seed=5, sample_interval_ms=4).generate(0, 30)


def test_detector_sees_stance_and_never_fires_in_swing():
    block = walk()
    stationary = StationaryDetector(ZuptParams(), 0.004).detect(block.acc_g, block.gyro_dps, 0.004)
    moving = block.moving
    assert not (stationary & moving).any() or (stationary & moving).mean() < 0.005
    # most of the still time is recognised (each stance loses the 0.1 s window at its start)
    assert (stationary & ~moving).sum() > 0.6 * (~moving).sum()


def test_detector_blocks_equal_batch():
    block = walk()
    batch = StationaryDetector(ZuptParams(), 0.004).detect(block.acc_g, block.gyro_dps, 0.004)
    det = StationaryDetector(ZuptParams(), 0.004)
    parts = [
        det.detect(block.acc_g[i : i + 101], block.gyro_dps[i : i + 101], 0.004)
        for i in range(0, len(block), 101)
    ]
    assert (np.concatenate(parts) == batch).all()


def test_thresholds_come_from_the_profile():
    params = ZuptParams.from_profile(
        {"zupt": {"gyro_threshold_dps": 100.0, "window_s": 0.02, "unknown": 1}}
    )
    assert params.gyro_threshold_dps == 100.0 and params.window_s == 0.02
    assert params.acc_tolerance_g == ZuptParams().acc_tolerance_g
    acc = np.tile([0.0, 0.0, 1.0], (10, 1))
    gyro = np.tile([0.0, 50.0, 0.0], (10, 1))
    assert quiet_samples(acc, gyro, params).all()
    assert not quiet_samples(acc, gyro, ZuptParams()).any()


def test_causal_velocity_resets_and_offline_anchors_each_segment_at_zero():
    n = 300
    t = np.arange(n) * 0.01
    dt = np.full(n, 0.01)
    acc = np.zeros((n, 3))
    acc[100:200, 0] = 1.0  # a push with no matching brake: velocity 1 m/s at the end of the segment
    stationary = np.zeros(n, bool)
    stationary[:100] = True
    stationary[200:] = True
    live = CausalZupt().velocity_from(acc, dt, stationary)
    assert (live[stationary] == 0).all()
    assert live[199, 0] > 0.9
    offline = offline_zupt_velocity(acc, t, dt, stationary)
    assert (offline[stationary] == 0).all()
    # the drift is removed in proportion to time: small near the segment's end
    assert abs(offline[199, 0]) < 0.02


def test_foot_preset_and_overrides():
    foot = ZuptParams.from_profile({"zupt": {"preset": "foot"}})
    assert foot.gyro_threshold_dps == 60.0 and foot.acc_tolerance_g == 0.1
    tweaked = ZuptParams.from_profile({"zupt": {"preset": "foot", "window_s": 0.2}})
    assert tweaked.window_s == 0.2 and tweaked.gyro_threshold_dps == 60.0
    assert ZuptParams.from_profile(None) == ZuptParams()


def test_a_chosen_preset_replaces_the_thresholds_a_device_profile_carries():
    from imuscope.core.calibration.profiles import load_profile
    from imuscope.core.motion.zupt import ZUPT_PRESETS, ZuptParams, with_zupt_preset, zupt_preset

    header = load_profile("SIM-1056").as_header(
        []
    )  # what a recording's header and the live pipeline get
    assert (
        ZuptParams.from_profile(header) == ZUPT_PRESETS["hand"]
    )  # it spells the hand thresholds out
    foot = with_zupt_preset(header, "foot")
    assert ZuptParams.from_profile(foot) == ZUPT_PRESETS["foot"] and zupt_preset(foot) == "foot"
    # the same when the header is nested as `process` passes it
    assert (
        ZuptParams.from_profile(with_zupt_preset({"profile": header}, "foot"))
        == ZUPT_PRESETS["foot"]
    )
    with pytest.raises(ValueError, match="sole"):
        with_zupt_preset(header, "sole")  # no such detector ("shoe" is one now: the INS's GLRT)


def test_the_plotted_detector_ratios_are_below_one_exactly_where_the_detector_sees_quiet():
    rng = np.random.default_rng(7)
    params = ZuptParams(acc_tolerance_g=0.05, gyro_threshold_dps=20.0)
    directions = rng.normal(size=(4000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    acc = directions * rng.uniform(0.9, 1.1, size=(4000, 1))  # straddles the ±0.05 g band
    gyro = rng.normal(scale=15.0, size=(4000, 3))
    acc_ratio, gyro_ratio = detector_ratios(acc, gyro, params)
    quiet = quiet_samples(acc, gyro, params)
    assert 0.1 < quiet.mean() < 0.6  # both outcomes well represented
    np.testing.assert_array_equal((acc_ratio < 1) & (gyro_ratio < 1), quiet)
