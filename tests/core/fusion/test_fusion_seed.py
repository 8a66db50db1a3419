"""The report's method (seed engine): every fix, the matrices against scipy, the variants.

Each "report fix" test computes the printed version too and shows it fails where ours does not.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imuscope.core.frames import (
    quat_angle_deg,
    quat_from_scipy_xyzw,
    quat_rotate,
    quat_rotate_inverse,
)
from imuscope.core.fusion import get_engine
from imuscope.core.calibration.apply import compass_latency_samples
from imuscope.core.fusion.report_matrices import (
    gravity_at_current_attitude,
    printed_rx,
    printed_ry,
    printed_rz,
    printed_translation,
    relative_rotation_row_matrix,
    row_vector_matrix,
    translation_row_vector,
)
from imuscope.core.fusion.seed import (
    angles_to_quat,
    attitude_angles,
    printed_attitude_angles,
    remove_gravity_fast,
    remove_gravity_report,
)
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock

FIELD_ENU = np.array([0.0, 0.20, -0.45])  # gauss, northern hemisphere (as the simulator's default)
rng = np.random.default_rng(42)


def random_quats(n, seed=0):
    return quat_from_scipy_xyzw(Rotation.random(n, random_state=seed).as_quat())


def readings(q):
    """Specific force (g) and compass (gauss) a still device at attitude q reads."""
    acc = quat_rotate_inverse(q, np.array([0.0, 0.0, 1.0]))
    mag = quat_rotate_inverse(q, FIELD_ENU)
    return acc, mag


# --- the printed matrices and their labels ---------------------------------------------------
def test_printed_matrices_turn_about_the_axes_the_mapping_states():
    angles = rng.uniform(-np.pi, np.pi, 200)
    for a in angles[:50]:
        np.testing.assert_allclose(
            printed_rx(a)[:3, :3], Rotation.from_euler("y", a).as_matrix(), atol=1e-12
        )
        np.testing.assert_allclose(
            printed_ry(a)[:3, :3], Rotation.from_euler("x", a).as_matrix(), atol=1e-12
        )
        np.testing.assert_allclose(
            printed_rz(a)[:3, :3], Rotation.from_euler("z", a).as_matrix(), atol=1e-12
        )


def test_row_vectors_rotate_by_the_transpose():
    # V · P (the report's use) equals Pᵀ v: the inverse rotation.
    v = rng.normal(size=3)
    a = 0.7
    np.testing.assert_allclose(
        np.append(v, 0) @ printed_rz(a),
        np.append(Rotation.from_euler("z", -a).apply(v), 0),
        atol=1e-12,
    )


def test_relative_rotation_matrix_from_printed_matrices_matches_scipy():
    for roll, pitch, yaw in rng.uniform(-3, 3, (500, 3)):
        r = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        m = relative_rotation_row_matrix(roll, pitch, yaw)
        np.testing.assert_allclose(m, row_vector_matrix(r.T), atol=1e-12)
        v = rng.normal(size=3)
        np.testing.assert_allclose((np.append(v, 0) @ m)[:3], r.T @ v, atol=1e-12)


def test_translation_belongs_in_the_bottom_row_for_row_vectors():
    point = np.array([1.0, 2.0, 3.0, 1.0])
    d = np.array([0.5, -1.0, 2.0])
    assert np.allclose(point @ translation_row_vector(d), [1.5, 1.0, 5.0, 1.0])
    # the printed form (D in the last column) leaves the point where it was and breaks w
    printed = point @ printed_translation(d)
    assert not np.allclose(printed[:3], [1.5, 1.0, 5.0])


# --- initial attitude: typo, atan2, yaw reference ------------------------------------------
def test_fixed_formulas_recover_any_attitude_within_numerical_precision():
    q = random_quats(2000)
    acc, mag = readings(q)
    est = angles_to_quat(*attitude_angles(acc, mag))
    assert quat_angle_deg(est, q).max() < 1e-6


def test_printed_ry_typo_gives_wrong_pitch():
    q = quat_from_scipy_xyzw(
        Rotation.from_euler("ZYX", [0.3, 0.4, 0.5]).as_quat()
    )  # roll 0.5, pitch 0.4
    acc, mag = readings(q)
    rx, ry, _ = attitude_angles(acc, mag)
    _, ry_printed, _ = printed_attitude_angles(acc, mag)
    assert ry == pytest.approx(0.4, abs=1e-12)
    assert abs(ry_printed - 0.4) > 0.1


def test_atan_loses_upside_down_and_backward_headings_atan2_does_not():
    # upside down (roll 150°) and heading South-West: atan folds both into ±90°
    q = quat_from_scipy_xyzw(
        Rotation.from_euler("ZYX", [np.deg2rad(-135), 0.2, np.deg2rad(150)]).as_quat()
    )
    acc, mag = readings(q)
    fixed = angles_to_quat(*attitude_angles(acc, mag))
    assert quat_angle_deg(fixed, q) < 1e-6
    rx_p, ry_p, rz_p = printed_attitude_angles(acc, mag)
    # even with the typo repaired, atan alone would put roll in (−90°, 90°)
    assert abs(np.rad2deg(rx_p)) < 90 and abs(np.rad2deg(attitude_angles(acc, mag)[0])) > 90


def test_report_rz_is_yaw_from_north():
    # sensor x pointing North, level: report Rz = 0, ENU yaw = 90°
    q = quat_from_scipy_xyzw(Rotation.from_euler("z", 90, degrees=True).as_quat())
    acc, mag = readings(q)
    assert attitude_angles(acc, mag)[2] == pytest.approx(0.0, abs=1e-12)


# --- gravity removal: the sign --------------------------------------------------------------
def test_gravity_removal_is_a_sum_pure_rotation_leaves_no_acceleration():
    q0 = random_quats(1, seed=3)[0]
    a0, _ = readings(q0)
    q = random_quats(300, seed=4)
    acc, _ = readings(q)
    lin = remove_gravity_report(acc, q, q0, a0)
    assert np.abs(lin).max() < 1e-9
    # the report's word, "difference": A − Ap'' leaves twice gravity
    ap2 = quat_rotate_inverse(q, quat_rotate(q0, -a0))
    wrong = quat_rotate(q, acc - ap2) * GRAVITY_MPS2
    np.testing.assert_allclose(np.linalg.norm(wrong, axis=1), 2 * GRAVITY_MPS2, rtol=1e-9)


def test_report_matrix_path_equals_engine_fast_path():
    q0 = random_quats(1, seed=5)[0]
    a0, _ = readings(q0)
    q = random_quats(50, seed=6)
    acc = readings(q)[0] + rng.normal(0, 0.2, (50, 3))  # with real motion
    r0 = Rotation.from_quat(np.roll(q0, -1)).as_matrix()
    for i in range(50):
        r_now = Rotation.from_quat(np.roll(q[i], -1)).as_matrix()
        yaw, pitch, roll = Rotation.from_matrix(r0.T @ r_now).as_euler("ZYX")
        ap2 = gravity_at_current_attitude(a0, roll, pitch, yaw)  # [−A0, 0] · M(R_Δ)
        report = r_now @ (acc[i] + ap2) * GRAVITY_MPS2
        fast = remove_gravity_fast(acc[i][:, None], q[i][:, None], q0, a0)[:, 0]
        np.testing.assert_allclose(report, fast, atol=1e-9)
    np.testing.assert_allclose(
        remove_gravity_report(acc, q, q0, a0), remove_gravity_fast(acc.T, q.T, q0, a0).T, atol=1e-9
    )


# --- the engine -------------------------------------------------------------------------------
def rotation_block(
    n=3000, dt=0.004, rate_dps=(20.0, -35.0, 50.0), seed=0, delay_samples=0, mag=True
):
    """Closed-form constant-rate rotation about a fixed axis from a known start attitude, still
    accelerometer at the rotation centre; compass optionally delayed by ``delay_samples``."""
    t = np.arange(n) * dt
    q0 = random_quats(1, seed=seed)[0]
    rate = np.deg2rad(np.array(rate_dps))
    still = 200  # the report initialises at rest
    angle_t = np.clip(t - still * dt, 0, None)
    dq = quat_from_scipy_xyzw(Rotation.from_rotvec(np.outer(angle_t, rate)).as_quat())
    from imuscope.core.frames import quat_multiply

    q = quat_multiply(q0, dq)
    acc, field = readings(q)
    # the gyro sample i covers (t[i−1], t[i]], as the engines integrate it
    gyro = np.where((t > still * dt)[:, None], np.rad2deg(rate), 0.0)
    if delay_samples:
        field = np.vstack([np.repeat(field[:1], delay_samples, 0), field[:-delay_samples]])
    return SampleBlock(
        time_s=t, acc_g=acc, gyro_dps=gyro, mag_gauss=field if mag else None, true_quat=q
    )


def test_seed_gyro_variant_tracks_pure_rotation_and_removes_gravity():
    block = rotation_block()
    out = get_engine("seed", init_samples=20).process(block)
    assert len(out) == len(block)
    # the 10-sample mean of the attitude is centred 4.5 samples back while the acceleration is 5
    # back: half a sample of lag at 64.6 °/s × 4 ms → 0.13°; bound 0.2° once the start-up window
    # (rest → rotation) has passed
    err = quat_angle_deg(out.quat, block.true_quat)
    assert err[:195].max() < 1e-9  # at rest: exact
    assert err[215:-10].max() < 0.2
    # 0.2° of tilt leaks 9.81 · sin(0.2°) = 0.034 m/s² of gravity
    assert np.linalg.norm(out.lin_acc_mps2[215:-10], axis=1).max() < 0.035


def test_seed_without_moving_average_would_be_noisier():
    # at rest with a noisy gyro: each output step of the 10-sample mean is the mean of 10 noise
    # increments, so its spread is 1/√10 ≈ 0.32 of the raw step's
    block = rotation_block(rate_dps=(0.0, 0.0, 0.0))
    noise = np.random.default_rng(1).normal(0, 3.0, block.gyro_dps.shape)
    noisy = SampleBlock(
        time_s=block.time_s,
        acc_g=block.acc_g,
        gyro_dps=block.gyro_dps + noise,
        mag_gauss=block.mag_gauss,
    )
    smooth = get_engine("seed", window_samples=10).process(noisy).quat
    raw = get_engine("seed", window_samples=1).process(noisy).quat
    jitter = lambda q: np.std(quat_angle_deg(q[1:], q[:-1]))
    assert jitter(smooth) < 0.5 * jitter(raw)


def test_seed_output_lags_by_half_the_window():
    engine = get_engine("seed")
    block = rotation_block(n=400)
    first = engine.update(block[:100])
    assert len(first) == 100 - 5  # five samples wait for the middle of the window
    rest = engine.update(block[100:])
    tail = engine.finish()
    assert len(first) + len(rest) + len(tail) == 400


def test_seed_constant_drift_correction_from_profile():
    block = rotation_block(n=5000)
    drift = np.array([0.05, -0.04, 0.06])  # °/s, the report's measured range
    drifting = SampleBlock(
        time_s=block.time_s,
        acc_g=block.acc_g,
        gyro_dps=block.gyro_dps + drift,
        mag_gauss=block.mag_gauss,
    )
    plain = quat_angle_deg(get_engine("seed").process(drifting).quat, block.true_quat)[-20]
    corrected = quat_angle_deg(
        get_engine("seed", profile={"gyro_drift_dps": drift.tolist()}).process(drifting).quat,
        block.true_quat,
    )[-20]
    assert plain > 0.5  # 20 s × 0.09 °/s
    assert corrected < 0.3


def test_compass_latency_default_and_from_profile():
    assert compass_latency_samples(None, 0.002) == 6  # 12 ms at 2 ms, the report's k = 6
    assert compass_latency_samples(None, 0.004) == 3
    assert compass_latency_samples({"compass_latency_samples": 7}, 0.002) == 7
    assert compass_latency_samples({"latency": {"latency_ms": 20}}, 0.004) == 5


def test_the_latency_of_a_recording_counts_its_raw_samples_not_the_display_interval():
    from imuscope.core.calibration.apply import profile_from_header

    # recorded from the app with the data interval at 16 ms: the file still holds every 4 ms sample
    header = {
        "data_interval_ms": 16.0,
        "sample_interval_ms": 4.0,
        "profile": {"compass_latency_ms": 12.0},
    }
    assert compass_latency_samples(profile_from_header(header), 0.004) == 3
    older = {
        "data_interval_ms": 10.0,
        "profile": {"compass_latency_ms": 20.0},
    }  # no sample interval written
    assert compass_latency_samples(profile_from_header(older), 0.010) == 2


def test_seed_compass_pairing_removes_the_compass_latency():
    # compass delayed by 6 samples at 2 ms (the report's k = 6), turning at 90 °/s about the
    # sensor's z: the unpaired attitude lags by 90 °/s × 12 ms ≈ 1.1°
    block = rotation_block(n=3000, dt=0.002, rate_dps=(0.0, 0.0, 90.0), delay_samples=6)
    paired = get_engine("seed-compass", profile={"compass_latency_samples": 6}).process(block)
    unpaired = get_engine("seed-compass", profile={"compass_latency_samples": 0}).process(block)
    moving = slice(300, -10)
    assert quat_angle_deg(paired.quat, block.true_quat)[moving].max() < 1e-6
    assert quat_angle_deg(unpaired.quat, block.true_quat)[moving].mean() > 0.5
    # tilt comes from the accelerometer sample the attitude is paired with: no gravity leaks
    assert np.abs(paired.lin_acc_mps2[moving]).max() < 1e-9


@pytest.mark.parametrize("name", ["seed", "seed-compass"])
def test_seed_batch_equals_blocks_and_state_round_trip(name):
    import json

    block = rotation_block(n=1500, delay_samples=3)
    batch = get_engine(name).process(block)
    engine = get_engine(name)
    parts = []
    cuts = [0, 7, 31, 400, 401, 900, 1500]
    for a, b in zip(cuts[:-1], cuts[1:]):
        parts.append(engine.update(block[a:b]))
        if b == 400:  # save, throw away, restore from JSON
            state = json.loads(json.dumps(engine.get_state()))
            engine = get_engine(name)
            engine.set_state(state)
    parts.append(engine.finish())
    from imuscope.core.fusion import EngineOutput

    streamed = EngineOutput.concat(parts)
    np.testing.assert_allclose(streamed.quat, batch.quat, atol=1e-12)
    np.testing.assert_allclose(streamed.lin_acc_mps2, batch.lin_acc_mps2, atol=1e-9)
