"""The simulated 1056 against its own ground truth, with independent checks of the physics."""

import numpy as np
import pytest

from imuscope.core.devices import open_device
from imuscope.core.frames import (
    quat_angle_deg,
    quat_from_rotvec,
    quat_multiply,
    quat_rotate_inverse,
)
from imuscope.core.samples import GRAVITY_MPS2
from imuscope.core.simulator import SCENARIOS, ErrorModel, Simulator, simulate
from imuscope.core.simulator.trajectory import Ramp, Trajectory


def integrate_gyro(block):
    """Orientation from the body rates alone (trapezoidal rate, exact exponential per step)."""
    rates = block.gyro_radps()
    dt = np.diff(block.time_s)
    q = np.empty((len(block), 4))
    q[0] = block.true_quat[0]
    for i in range(1, len(block)):
        step = 0.5 * (rates[i - 1] + rates[i]) * dt[i - 1]
        q[i] = quat_multiply(q[i - 1], quat_from_rotvec(step))
    return q


@pytest.mark.parametrize("scenario", ["rotate", "walk", "figure8"])
def test_noise_free_gyro_integrates_to_the_true_orientation(scenario):
    block = simulate(scenario, seed=3, sample_interval_ms=1.0, errors=ErrorModel.ideal())
    error_deg = quat_angle_deg(integrate_gyro(block), block.true_quat)
    assert error_deg.max() < 0.1, (
        f"{scenario}: gyro integration drifts {error_deg.max():.3f}° from the truth"
    )


def test_accelerometer_at_rest_reads_gravity_in_the_sensor_frame():
    block = simulate("rest", duration_s=5, errors=ErrorModel.ideal())
    expected = quat_rotate_inverse(block.true_quat, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(block.acc_g, expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(block.acc_g, axis=1), 1.0, atol=1e-12)


def test_accelerometer_in_motion_is_specific_force_of_the_true_path():
    block = simulate("figure8", seed=1, sample_interval_ms=1.0, errors=ErrorModel.ideal())
    dt = 0.001
    # independent oracle: differentiate the true position numerically (central differences)
    acc_world = (block.true_pos_m[2:] - 2 * block.true_pos_m[1:-1] + block.true_pos_m[:-2]) / dt**2
    expected = quat_rotate_inverse(block.true_quat[1:-1], acc_world / GRAVITY_MPS2 + [0, 0, 1.0])
    # central differences are exact to O(dt²) except where a component's jerk steps (its ends)
    error_g = np.abs(block.acc_g[1:-1] - expected).max(axis=1)
    assert error_g.max() < 1e-4 and np.median(error_g) < 1e-6
    assert np.ptp(np.linalg.norm(block.acc_g, axis=1)) > 0.05  # it really moves


def test_compass_is_the_world_field_rotated_distorted_and_delayed():
    hard = (0.12, -0.3, 0.05)
    soft = ((1.1, 0.05, 0.0), (0.05, 0.9, 0.02), (0.0, 0.02, 1.05))
    errors = ErrorModel.ideal(hard_iron_gauss=hard, soft_iron=soft, compass_delay_ms=12.0)
    block = simulate("rotate", seed=0, sample_interval_ms=4.0, errors=errors)
    field = np.array(errors.field_enu_gauss)
    lag = 3  # 12 ms at 4 ms per sample: sample k shows the attitude of sample k − 3
    rotated = quat_rotate_inverse(block.true_quat[:-lag], field)
    expected = rotated @ np.array(soft).T + np.array(hard)
    np.testing.assert_allclose(block.mag_gauss[lag:], expected, atol=1e-12)
    # and not the undelayed attitude: the delay is visible while turning
    undelayed = quat_rotate_inverse(block.true_quat[lag:], field) @ np.array(soft).T + np.array(
        hard
    )
    assert np.max(np.abs(block.mag_gauss[lag:] - undelayed)) > 0.01


def test_default_errors_have_the_1056s_figures():
    sim = Simulator("rest", seed=5)
    block = sim.generate(0, 60)
    gyro_bias = sim.errors.gyro_bias_dps
    assert np.all((np.abs(gyro_bias) >= 0.04) & (np.abs(gyro_bias) <= 0.06))
    np.testing.assert_allclose(block.gyro_dps.mean(axis=0), gyro_bias, atol=0.01)
    np.testing.assert_allclose(block.gyro_dps.std(axis=0), 0.095, rtol=0.1)
    acc_noise = (block.acc_g - block.acc_g.mean(axis=0)).std(axis=0)
    np.testing.assert_allclose(
        acc_noise, 280e-6, rtol=0.25
    )  # quantisation step 229 µg adds a little
    # compass: ~7 samples (28 ms) missing each second
    dropped_per_s = np.count_nonzero(~block.mag_valid) / block.duration_s
    assert 6.0 <= dropped_per_s <= 8.0
    assert np.all(np.isnan(block.mag_gauss[~block.mag_valid]))
    # quantised to the converters' counts
    counts = block.acc_g * 4369.0
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)


def test_saturation_clamps_and_flags():
    sim = Simulator("rest", seed=0, errors=ErrorModel.ideal(saturation=True))
    # a spin of 3 turns in 2 s peaks near 1000 °/s, past the 1056's ±400 °/s
    sim.trajectory = Trajectory(4.0, [0] * 6, [Ramp(2, 1.0, 3.0, 6 * np.pi)])
    block = sim.generate(0, 4)
    assert np.nanmax(np.abs(block.gyro_dps)) == pytest.approx(400.0)
    assert np.any(~block.gyro_valid) and np.all(block.gyro_valid[:200])
    assert np.all(np.abs(block.gyro_dps[~block.gyro_valid]).max(axis=1) == 400.0)


def test_generation_is_seeded_and_independent_of_chunking():
    sim = Simulator("mixed", seed=11)
    whole = sim.generate(0, 30)
    parts = [
        Simulator("mixed", seed=11).generate(a, b) for a, b in [(0, 7.3), (7.3, 19.99), (19.99, 30)]
    ]
    joined = type(whole).concat(parts)
    np.testing.assert_array_equal(joined.time_s, whole.time_s)
    for name in ("acc_g", "gyro_dps", "mag_gauss"):
        np.testing.assert_array_equal(getattr(joined, name), getattr(whole, name))
    other = Simulator("mixed", seed=12).generate(0, 30)
    assert not np.allclose(other.gyro_dps, whole.gyro_dps)


@pytest.mark.parametrize("interval_ms", [2.0, 4.0, 10.0, 20.0])
def test_any_sample_interval(interval_ms):
    block = simulate("rest", duration_s=2.0, sample_interval_ms=interval_ms)
    np.testing.assert_allclose(np.diff(block.time_s), interval_ms / 1000.0)
    assert len(block) == round(2000 / interval_ms)


def test_every_scenario_starts_and_ends_at_rest_in_the_same_place():
    for name in SCENARIOS:
        block = simulate(name, errors=ErrorModel.ideal())
        assert not block.moving[0] and not block.moving[-1], name
        np.testing.assert_allclose(
            block.true_pos_m[-1], block.true_pos_m[0], atol=1e-9, err_msg=name
        )
        assert quat_angle_deg(block.true_quat[-1], block.true_quat[0]) < 1e-6, name


def test_walk_has_stance_phases_with_the_foot_still():
    block = simulate("walk", errors=ErrorModel.ideal())
    stance = ~block.moving
    assert 0.3 < stance.mean() < 0.6
    np.testing.assert_allclose(np.linalg.norm(block.acc_g[stance], axis=1), 1.0, atol=1e-9)
    travelled = np.sum(np.linalg.norm(np.diff(block.true_pos_m[:, :2], axis=0), axis=1))
    assert travelled == pytest.approx(16 * 1.4, rel=0.01)


def test_sim_device_timeline_survives_the_counter_wrap():
    with open_device("sim://?scenario=rest&duration_s=140&block_ms=1000") as device:
        blocks = []
        while not device.exhausted:
            block = device.read(0.1)
            if block is not None:
                blocks.append(block)
    times = np.concatenate([b.time_s for b in blocks])
    assert times[-1] == pytest.approx(140.0)  # two wraps of the 65.536 s counter
    np.testing.assert_allclose(np.diff(times), 0.004, atol=1e-9)
