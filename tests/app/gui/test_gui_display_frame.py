"""The plots' data (Qt-free): the diagnostics lanes and curves, and the stationary detector's view.

What a user reads off the plots must be what processing did: the detector plot crosses 1 exactly
where the detector's own test (imuscope.core.motion.zupt.quiet_samples) flips, with the thresholds of the preset
in use; the gyro bias curve and the acceleration-rejection lane are the engine's own outputs.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")  # imuscope.app.gui imports Qt on package import

from imuscope.core.session.display_frame import DETECTOR_CLIP, display_columns  # noqa: E402
from imuscope.core.session.plot_table import all_columns  # noqa: E402
from imuscope.core.motion.pipeline import process_block  # noqa: E402
from imuscope.core.simulator import simulate  # noqa: E402
from imuscope.core.motion.zupt import ZUPT_PRESETS, quiet_samples  # noqa: E402


@pytest.fixture(scope="module")
def mixed():
    block = simulate("mixed", duration_s=30.0, seed=3)
    return block, process_block(block, engine="fusion")


@pytest.mark.parametrize("preset", ["hand", "foot"])
def test_detector_plot_crosses_one_where_the_detector_flips(mixed, preset):
    block, results = mixed
    params = ZUPT_PRESETS[preset]
    columns = display_columns(block, results, params)
    below = (columns["zupt_acc_ratio"] < 1) & (columns["zupt_gyro_ratio"] < 1)
    quiet = quiet_samples(block.acc_g, block.gyro_dps, params)
    valid = block.acc_valid & block.gyro_valid
    assert quiet.any() and (~quiet).any()
    np.testing.assert_array_equal(below[valid], quiet[valid])
    assert np.nanmax(columns["zupt_gyro_ratio"]) == DETECTOR_CLIP  # motion is clipped, not scaled
    assert (columns["zupt_threshold"] == 1).all()


def test_looser_thresholds_give_smaller_ratios(mixed):
    block, results = mixed
    hand = display_columns(block, results, ZUPT_PRESETS["hand"])
    foot = display_columns(block, results, ZUPT_PRESETS["foot"])
    unclipped = hand["zupt_gyro_ratio"] < 1
    np.testing.assert_allclose(
        foot["zupt_gyro_ratio"][unclipped],
        hand["zupt_gyro_ratio"][unclipped] * 8.0 / 60.0,
        rtol=1e-12,
    )


def test_bias_curve_and_rejection_lane_are_the_engines_outputs(mixed):
    block, results = mixed
    columns = display_columns(block, results)
    bias = results.diagnostics["gyro_bias_dps"]
    for i, axis in enumerate("xyz"):
        np.testing.assert_array_equal(columns[f"gyro_bias_dps_{axis}"], bias[:, i])
    np.testing.assert_array_equal(
        columns["flag_acc_rejected"], results.diagnostics["acc_rejected"].astype(float)
    )
    assert set(all_columns()) <= set(columns) | {"time_s"}  # every plotted column is provided


def test_without_results_the_engine_curves_are_empty_but_the_detector_is_drawn(mixed):
    block, _ = mixed
    columns = display_columns(block, None)
    assert (
        np.isnan(columns["gyro_bias_dps_x"]).all() and np.isnan(columns["flag_acc_rejected"]).all()
    )
    assert np.isfinite(columns["zupt_gyro_ratio"]).any()


def test_the_magnitudes_beside_each_sensor_and_the_ground_speed(mixed):
    block, results = mixed
    columns = display_columns(block, results)
    at_rest = results.stationary
    assert at_rest.any()
    # at rest |a| reads 1 g within the accelerometer's noise and bias, and |ω| is what the detector tests
    assert np.nanmedian(np.abs(columns["acc_norm_g"][at_rest] - 1.0)) < 0.01
    np.testing.assert_allclose(columns["gyro_norm_dps"], np.sqrt((block.gyro_dps**2).sum(axis=1)))
    speed = columns["speed_mps"]
    np.testing.assert_allclose(speed, np.hypot(results.vel_mps[:, 0], results.vel_mps[:, 1]))
    assert (speed[at_rest] == 0).all() and speed.max() > 0.3  # ZUPT holds it at 0; the walk moves
    empty = display_columns(block, None)
    assert np.isnan(empty["speed_mps"]).all()  # no results yet: no speed


def test_the_compass_yaw_follows_the_yaw_until_a_magnet_pulls_the_field():
    import dataclasses

    from imuscope.core.frames import quat_rotate, quat_rotate_inverse

    block = simulate("rest", duration_s=20.0, seed=4)
    results = process_block(block, engine="tuned")
    before = display_columns(block, results)
    gap = (before["compass_yaw_deg"] - before["yaw_deg"] + 180) % 360 - 180
    # the unit's hard iron is not corrected here, so the compass and the fusion differ by a fixed
    # amount; both read the same field, so at rest the gap holds still
    assert np.nanstd(gap[-2500:]) < 0.5
    # a magnet near the board for the last 8 s turns the measured field 40° about the vertical
    late = block.time_s > block.time_s[-1] - 8.0
    turn = np.tile([np.cos(np.deg2rad(20)), 0.0, 0.0, np.sin(np.deg2rad(20))], (late.sum(), 1))
    mag = block.mag_gauss.copy()
    mag[late] = quat_rotate_inverse(
        results.quat[late], quat_rotate(turn, quat_rotate(results.quat[late], mag[late]))
    )
    after = display_columns(dataclasses.replace(block, mag_gauss=mag), results)
    moved = (after["compass_yaw_deg"] - before["compass_yaw_deg"] + 180) % 360 - 180
    np.testing.assert_allclose(
        np.nanmedian(moved[late]), -40.0, atol=0.5
    )  # the compass follows the magnet
    assert np.nanmax(np.abs(moved[~late])) < 1e-9
    assert np.isnan(after["compass_yaw_deg"][~block.mag_valid]).all()  # a dropout: no compass yaw
