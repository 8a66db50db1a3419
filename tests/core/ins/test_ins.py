"""The INS engine (imuscope.core.ins): the filter against closed-form motion, the detectors against their
definitions, the ``auto`` preset on the shared recordings, the smoother's covariance replay, the
results columns, divergence handling.

The PyShoe trials are a few seconds each here (the benchmark runs them whole).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imuscope.core.ins import detectors
from imuscope.core.ins.filter import FilterNoise, forward, smooth
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock
from tests.support.data import shared_data


def _noise(**changes) -> FilterNoise:
    values = {
        "acc_noise": 0.05,
        "gyro_noise": np.radians(0.05),
        "acc_bias_walk": 1e-4,
        "gyro_bias_walk": 1e-6,
        "zero_velocity_sd": 0.01,
        "zero_rate_sd": np.inf,
        "heading_sd": np.inf,
        "initial_sd": (1e-4,) * 3
        + (1e-2,) * 3
        + (np.radians(1.0),) * 2
        + (1e-4,)
        + (0.05,) * 3
        + (0.005,) * 3,
    }
    values.update(changes)
    return FilterNoise(**values)


def _specific_force(rot_sensor_to_enu: Rotation, acc_enu_mps2: np.ndarray) -> np.ndarray:
    """What an ideal accelerometer reads: R⁻¹ (a − g), g pointing down."""
    return rot_sensor_to_enu.inv().apply(acc_enu_mps2 + np.array([0.0, 0.0, GRAVITY_MPS2]))


def test_strapdown_follows_closed_form_motion():
    # a tilted board accelerated along east by a(t) = A sin(2πt/T): v = AT/2π (1 − cos), p = AT/2π (t − T/2π sin)
    dt, duration, amplitude, period = 0.002, 4.0, 0.8, 4.0
    t = np.arange(0.0, duration, dt)
    acc_enu = np.zeros((len(t), 3))
    acc_enu[:, 0] = amplitude * np.sin(2 * np.pi * t / period)
    attitude = Rotation.from_euler("xyz", [10.0, -20.0, 35.0], degrees=True)
    force = _specific_force(attitude, acc_enu)
    run = forward(
        force,
        np.zeros((len(t), 3)),
        np.r_[0.0, np.diff(t)],
        np.zeros(len(t), bool),
        np.zeros(len(t), bool),
        _noise(),
        attitude.as_matrix(),
    )
    w = 2 * np.pi / period
    expected_p = amplitude / w * (t - np.sin(w * t) / w)
    assert run.pos[-1, 0] == pytest.approx(expected_p[-1], rel=1e-3)
    assert np.abs(run.pos[:, 1:]).max() < 1e-6
    assert np.abs(run.vel[:, 0] - amplitude / w * (1 - np.cos(w * t))).max() < 2e-3


def test_rotation_integrates_like_scipy():
    rng = np.random.default_rng(3)
    n, dt = 2000, 0.004
    gyro = rng.normal(0.0, 1.0, (n, 3))  # rad/s, held over each step
    run = forward(
        np.tile([0.0, 0.0, GRAVITY_MPS2], (n, 1)),
        gyro,
        np.r_[0.0, np.full(n - 1, dt)],
        np.zeros(n, bool),
        np.zeros(n, bool),
        _noise(),
        np.eye(3),
    )
    expected = Rotation.identity()
    for k in range(1, n):
        expected = expected * Rotation.from_rotvec(gyro[k] * dt)
    assert np.abs(run.rot[-1] - expected.as_matrix()).max() < 1e-9


def test_zero_velocity_updates_bound_a_biased_accelerometer_and_learn_its_bias():
    # a still board whose accelerometer has a 0.05 m/s² bias on x: without updates the position
    # runs off as ½·b·t²; with them it stays put and the bias is found
    n, dt = 5000, 0.004
    force = np.tile([0.05, 0.0, GRAVITY_MPS2], (n, 1))
    steps = np.r_[0.0, np.full(n - 1, dt)]
    free = forward(
        force, np.zeros((n, 3)), steps, np.zeros(n, bool), np.zeros(n, bool), _noise(), np.eye(3)
    )
    held = forward(
        force, np.zeros((n, 3)), steps, np.ones(n, bool), np.ones(n, bool), _noise(), np.eye(3)
    )
    assert free.pos[-1, 0] == pytest.approx(0.5 * 0.05 * (dt * (n - 1)) ** 2, rel=0.05)
    assert np.abs(held.pos).max() < 0.005
    # at rest a horizontal bias and a tilt are not separable: between them they explain the reading,
    # so the estimated specific force in ENU is gravity's alone
    force_enu = held.rot[-1] @ (force[-1] - held.acc_bias[-1])
    assert np.abs(force_enu[:2]).max() < 1e-3 and held.acc_bias[-1, 0] > 0.001
    assert held.pos_var[-1, 0] < free.pos_var[-1, 0]


def test_smoother_replays_the_forward_covariances_and_reduces_uncertainty():
    # a walk-like pattern: rest, 0.6 s of motion, rest…: the smoothed position sd peaks mid-motion
    # and never exceeds the filter's
    dt = 0.005
    t = np.arange(0.0, 12.0, dt)
    phase = t % 1.2
    moving = phase > 0.6
    acc_enu = np.zeros((len(t), 3))
    acc_enu[:, 0] = np.where(moving, 3.0 * np.sin(2 * np.pi * (phase - 0.6) / 0.6), 0.0)
    rng = np.random.default_rng(0)
    force = _specific_force(Rotation.identity(), acc_enu) + rng.normal(0, 0.02, (len(t), 3))
    gyro = rng.normal(0, np.radians(0.05), (len(t), 3))
    still = ~moving
    noise = _noise()
    run = forward(
        force, gyro, np.r_[0.0, np.diff(t)], still, still, noise, np.eye(3), checkpoint_samples=97
    )
    result = smooth(run, force, gyro, np.r_[0.0, np.diff(t)], noise)
    assert np.all(result.pos_var <= run.pos_var * (1 + 1e-9) + 1e-15)
    # each stride moves the board by ∫∫ a: 3·0.6²/(2π) m = 0.172 m; 10 strides
    assert result.pos[-1, 0] == pytest.approx(10 * 3.0 * 0.6**2 / (2 * np.pi), rel=0.03)
    assert result.pos_var[-1, 0] == pytest.approx(
        run.pos_var[-1, 0]
    )  # the last sample: nothing after it


def test_detectors_match_their_definitions():
    rng = np.random.default_rng(1)
    acc = rng.normal([0.0, 0.0, GRAVITY_MPS2], 0.3, (50, 3))
    gyro = rng.normal(0.0, 0.2, (50, 3))
    window, k = 5, 20
    rows = slice(k - 2, k + 3)  # the centred window of sample k
    mean = acc[rows].mean(axis=0)
    shoe = np.mean(
        np.sum((acc[rows] - GRAVITY_MPS2 * mean / np.linalg.norm(mean)) ** 2, axis=1) / 0.01**2
        + np.sum(gyro[rows] ** 2, axis=1) / np.radians(0.1) ** 2
    )
    assert detectors.shoe_statistic(acc, gyro, window)[k] == pytest.approx(shoe, rel=1e-9)
    assert detectors.ared_statistic(gyro, window)[k] == pytest.approx(
        np.degrees(np.sqrt(np.mean(np.sum(gyro[rows] ** 2, axis=1))))
    )
    assert detectors.amvd_statistic(acc, window)[k] == pytest.approx(
        np.sqrt(np.mean(np.sum((acc[rows] - mean) ** 2, axis=1))) / GRAVITY_MPS2
    )
    pairs = [np.linalg.norm(a - b) for a in acc[rows] for b in acc[rows]]
    assert detectors.mbgtd_statistic(acc, window)[k] == pytest.approx(max(pairs) / GRAVITY_MPS2)


def test_detector_presets_parse_and_sweep():
    from imuscope.core.motion.zupt import (
        detector_spec,
        detector_sweep,
        is_detector_parameter,
        parse_detector_spec,
    )

    assert parse_detector_spec("shoe:shoe_threshold=3e5") == ("shoe", {"shoe_threshold": 3e5})
    assert detector_spec("ared", {"ared_threshold_dps": 20.0}) == "ared"
    assert is_detector_parameter("mbgtd_threshold_g")
    assert detector_sweep(None, ["shoe_threshold=1e4,1e5"]) == ["shoe:shoe_threshold=10000", "shoe"]
    with pytest.raises(ValueError, match="shoe_threshold"):
        parse_detector_spec("shoe:shoe_threshold=-1")
    with pytest.raises(ValueError, match="unknown ZUPT preset"):
        parse_detector_spec("sole")


def _pyshoe(name="2017-11-22-11-22-03.mat", seconds=None):
    import scipy.io

    path = shared_data() / "pyshoe" / name
    if not path.exists():
        pytest.skip(f"shared data file {path} not found (set IMUSCOPE_SHARED_DATA)")
    mat = scipy.io.loadmat(path)
    imu, ts = mat["imu"], mat["ts"].ravel()
    n = len(ts) if seconds is None else int(np.searchsorted(ts, ts[0] + seconds))
    block = SampleBlock.from_si(ts[:n], acc_mps2=imu[:n, :3], gyro_radps=imu[:n, 3:])
    return block, mat["gt"][:n] * [1.0, -1.0, 1.0], mat


def test_auto_finds_the_stances_of_a_foot_mounted_walk():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    block, truth, mat = _pyshoe(seconds=12.0)
    engine = get_engine("ins", offline=True)
    results = process_block(block, engine=engine, offline=True)
    assert engine.choice["kind"] == "foot-mounted walk" and engine.choice["detector"].startswith(
        "shoe"
    )
    # the Vicon's own stance labels are study material: here only to check what auto found
    vicon = mat["zv_vicon_opt"].ravel()[: len(block)].astype(bool)
    still = results.stationary
    assert (
        np.mean(vicon[still]) > 0.95
    )  # what it calls still is a stance (chance: the Vicon's ~65 %)
    assert (
        np.mean(still[vicon]) > 0.45
    )  # and it holds much of each (the Vicon's labels are generous)
    runs = np.flatnonzero(np.diff(np.r_[0, vicon.astype(int), 0]))
    found = [still[a:b].any() for a, b in zip(runs[0::2], runs[1::2]) if b - a > 20]
    assert np.mean(found) > 0.9  # nearly every stance of the walk has its zero-velocity update
    # the trajectory: the ground distance from the start, sample by sample, within 0.2 m of the truth's
    from_start = lambda p: np.linalg.norm(p[:, :2] - p[0, :2], axis=1)
    assert np.abs(from_start(results.pos_m) - from_start(truth)).mean() < 0.2
    assert from_start(truth).max() > 1.5  # (it does go somewhere)
    sd = results.diagnostics["pos_sd_m"]
    within_rest = still[1:] & still[:-1]
    assert np.abs(np.diff(sd[:, 0]))[within_rest].max() < 0.002  # at rest the uncertainty holds
    assert sd[-1, 0] > sd[10, 0]  # it grows as the walk goes on (the heading is not observed)


def test_explicit_detector_wins_over_auto():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.motion.zupt import with_zupt_preset

    block, _, _ = _pyshoe(seconds=6.0)
    profile = with_zupt_preset(None, "ared:ared_threshold_dps=30")
    engine = get_engine("ins", profile=profile, offline=True)
    process_block(block, engine=engine, offline=True, profile=profile)
    assert (
        engine.choice["preset"] == "ared:ared_threshold_dps=30"
        and engine.choice["kind"] == "as asked"
    )


def test_a_log_without_rests_falls_back_with_a_warning():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    t = np.arange(0.0, 6.0, 0.004)
    gyro = np.column_stack(
        [40 * np.sin(t), 30 * np.cos(0.7 * t), np.full_like(t, 25.0)]
    )  # always turning
    block = SampleBlock(t, acc_g=np.tile([0.0, 0.0, 1.0], (len(t), 1)), gyro_dps=gyro)
    engine = get_engine("ins", offline=True)
    results = process_block(block, engine=engine, offline=True)
    assert engine.choice["fallback"] and "no rest" in engine.choice["warnings"][0]
    assert "pos_sd_m" not in results.diagnostics and len(results) == len(t)


def test_too_short_a_log_falls_back():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    t = np.arange(0.0, 1.0, 0.004)
    block = SampleBlock(
        t, acc_g=np.tile([0.0, 0.0, 1.0], (len(t), 1)), gyro_dps=np.zeros((len(t), 3))
    )
    engine = get_engine("ins", offline=True)
    process_block(block, engine=engine, offline=True)
    assert engine.choice["kind"] == "too short" and engine.choice["warnings"]


def test_nan_readings_restart_the_filter_and_flag_samples():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.motion.zupt import with_zupt_preset

    block, _, _ = _pyshoe(seconds=8.0)
    acc = block.acc_g.copy()
    acc[700] = 1e200  # a reading no accelerometer gives: the state blows up there
    broken = SampleBlock(
        block.time_s, acc_g=acc, gyro_dps=block.gyro_dps, acc_valid=np.ones(len(acc), bool)
    )
    profile = with_zupt_preset(None, "shoe")
    engine = get_engine("ins", profile=profile, offline=True)
    results = process_block(broken, engine=engine, offline=True, profile=profile)
    assert np.all(np.isfinite(results.pos_m))
    assert engine.choice["restarts_s"] and results.diagnostics["ins_flagged"][700]
    assert not results.diagnostics["ins_flagged"][-1]


def test_results_csv_has_the_enu_uncertainty_columns(tmp_path):
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.logs.results import RESULT_COLUMNS
    from imuscope.core.logs.results_csv import write_results_csv
    from imuscope.core.motion.zupt import with_zupt_preset

    block, _, _ = _pyshoe(seconds=4.0)
    profile = with_zupt_preset(None, "shoe")
    results = process_block(
        block,
        engine=get_engine("ins", profile=profile, offline=True),
        offline=True,
        profile=profile,
    )
    out = tmp_path / "r.csv"
    write_results_csv(results, out)
    header = out.read_text().splitlines()[0].split(",")
    assert header[: len(RESULT_COLUMNS)] == list(
        RESULT_COLUMNS
    )  # the fixed contract first, unchanged
    assert {"pos_sd_e_m", "pos_sd_n_m", "pos_sd_u_m"} <= set(header)
    rows = np.genfromtxt(out, delimiter=",", skip_header=1)
    assert rows[-1, header.index("pos_sd_e_m")] == pytest.approx(
        results.diagnostics["pos_sd_m"][-1, 0], abs=1e-6
    )


def test_python_and_compiled_loops_agree():
    from imuscope.core.ins import kernel

    if not kernel.compiled():
        pytest.skip("numba is not installed: only the Python loops run")
    rng = np.random.default_rng(5)
    n = 600
    force = rng.normal([0, 0, GRAVITY_MPS2], 0.5, (n, 3))
    gyro = rng.normal(0, 0.3, (n, 3))
    still = (np.arange(n) // 50) % 2 == 0
    args = (force, gyro, np.r_[0.0, np.full(n - 1, 0.005)], still, still)
    compiled = forward(*args, _noise(zero_rate_sd=0.01), np.eye(3), checkpoint_samples=64)
    saved = kernel._KERNELS
    try:
        kernel._KERNELS = None
        plain = forward(*args, _noise(zero_rate_sd=0.01), np.eye(3), checkpoint_samples=64)
        plain_smooth = smooth(plain, force, gyro, args[2], _noise(zero_rate_sd=0.01))
    finally:
        kernel._KERNELS = saved
    compiled_smooth = smooth(compiled, force, gyro, args[2], _noise(zero_rate_sd=0.01))
    assert np.allclose(compiled.pos, plain.pos, atol=1e-9) and np.allclose(
        compiled_smooth.pos, plain_smooth.pos, atol=1e-9
    )


def _synthetic_walk(
    strides=16,
    rate_hz=200.0,
    stride_m=1.2,
    turn_every=4,
    rise_m=0.0,
    seed=None,
    acc_noise_mps2=0.0,
    gyro_noise_radps=0.0,
):
    """A foot walking a closed square (``turn_every`` strides a side, a 90° left turn in each
    swing of a corner stride): each stride 0.45 s of stance (still) and 0.55 s of swing, in which
    the foot moves ``stride_m`` forward on a smooth profile, lifts 0.1 m and pitches ±30°;
    ``rise_m`` more height at each stance (a stair). → (specific force (n, 3) m/s², gyro (n, 3)
    rad/s, stance (n,) bool, position (n, 3) m ENU, Δt (n,) s), the readings from the pose by
    finite differences on a 10× finer grid."""
    fine = 10
    dt = 1.0 / (rate_hz * fine)
    stance_s, swing_s = 0.45, 0.55
    t = np.arange(0.0, strides * (stance_s + swing_s) + stance_s, dt)
    stride = np.minimum((t // (stance_s + swing_s)).astype(int), strides)
    tau = np.clip(
        (t - stride * (stance_s + swing_s) - stance_s) / swing_s, 0.0, 1.0
    )  # 0…1 in the swing
    done = stride >= strides
    tau[done] = 0.0
    smooth_step = tau - np.sin(2 * np.pi * tau) / (
        2 * np.pi
    )  # 0 → 1, zero velocity and acceleration at both ends
    corners = (np.arange(strides + 1) % turn_every) == turn_every - 1
    yaw_before = np.concatenate([[0.0], np.cumsum(np.where(corners, np.pi / 2, 0.0))])[:-1]
    yaw = yaw_before[np.minimum(stride, strides - 1)] + np.where(
        corners[np.minimum(stride, strides - 1)] & ~done, np.pi / 2 * smooth_step, 0.0
    )
    yaw[done] = yaw_before[-1] + (np.pi / 2 if corners[strides - 1] else 0.0)
    # the ground track: each stride moves stride_m along the heading at the swing's start
    starts = np.zeros((strides + 1, 2))
    for k in range(strides):
        starts[k + 1] = starts[k] + stride_m * np.array(
            [np.cos(yaw_before[k]), np.sin(yaw_before[k])]
        )
    k = np.minimum(stride, strides)
    heading_of_step = yaw_before[np.minimum(k, strides - 1)]
    step = np.where(done, 0.0, stride_m * smooth_step)
    pos = np.zeros((len(t), 3))
    pos[:, 0] = starts[k, 0] + step * np.cos(heading_of_step)
    pos[:, 1] = starts[k, 1] + step * np.sin(heading_of_step)
    pos[:, 2] = 0.1 * np.sin(np.pi * tau) ** 2 + rise_m * (k + smooth_step * ~done)
    pitch = np.radians(30.0) * np.sin(2 * np.pi * tau)
    rot = Rotation.from_euler("ZY", np.column_stack([yaw, pitch]))
    # readings at the coarse samples: central differences on the fine grid
    vel = np.gradient(pos, dt, axis=0)
    acc_enu = np.gradient(vel, dt, axis=0)
    rel = (rot[:-1].inv() * rot[1:]).as_rotvec() / dt  # body rate between fine samples
    gyro_fine = np.vstack([rel[:1], 0.5 * (rel[1:] + rel[:-1]), rel[-1:]])
    rows = np.arange(0, len(t), fine)
    force = _specific_force(rot[rows], acc_enu[rows])
    gyro = gyro_fine[rows]
    rng = np.random.default_rng(seed)
    if acc_noise_mps2:
        force = force + rng.normal(0.0, acc_noise_mps2, force.shape)
    if gyro_noise_radps:
        gyro = gyro + rng.normal(0.0, gyro_noise_radps, gyro.shape)
    stance = (tau[rows] <= 0.0) | (tau[rows] >= 1.0)
    return force, gyro, stance, pos[rows], np.r_[0.0, np.full(len(rows) - 1, 1.0 / rate_hz)]


def _foot_noise(**changes):
    return _noise(**{"acc_noise": 0.05, "gyro_noise": np.radians(0.05), **changes})


def test_a_simulated_foot_walk_closes_its_loop():
    # 16 strides round a 4.8 m square, 19 m, the foot pitching ±30° in each swing: exact readings,
    # the true stances. On the ground it closes; in height the mechanisation's own error at 200 Hz
    # sinks it a few cm, which the stance height update removes
    force, gyro, stance, truth, dt = _synthetic_walk()
    assert np.linalg.norm(truth[-1] - truth[0]) < 1e-6  # the square closes
    plain = smooth(
        forward(force, gyro, dt, stance, stance, _foot_noise(), np.eye(3)),
        force,
        gyro,
        dt,
        _foot_noise(),
    )
    assert np.linalg.norm(plain.pos[-1, :2] - plain.pos[0, :2]) < 0.02  # m, after 19 m
    assert np.abs(plain.pos[:, :2] - truth[:, :2]).max() < 0.05
    held_noise = _foot_noise(stance_height_sd=0.003)
    held = smooth(
        forward(force, gyro, dt, stance, stance, held_noise, np.eye(3)), force, gyro, dt, held_noise
    )
    assert np.linalg.norm(held.pos[-1] - held.pos[0]) < 0.02  # in 3D


def test_the_stance_height_update_stops_the_climb_and_keeps_a_stair():
    # a 1 % scale error on the sensor's z axis: each swing's vertical acceleration integrates to a
    # height error the zero-velocity updates cannot see
    force, gyro, stance, truth, dt = _synthetic_walk()
    skewed = force * [1.0, 1.0, 1.01]
    rot0 = np.eye(3)
    free = smooth(
        forward(skewed, gyro, dt, stance, stance, _foot_noise(), rot0),
        skewed,
        gyro,
        dt,
        _foot_noise(),
    )
    held_noise = _foot_noise(stance_height_sd=0.003)
    held = smooth(
        forward(skewed, gyro, dt, stance, stance, held_noise, rot0), skewed, gyro, dt, held_noise
    )
    assert abs(free.pos[-1, 2]) > 0.025  # m: it climbs or sinks without the update
    assert abs(held.pos[-1, 2]) < 0.01
    assert np.abs(held.pos[stance, 2]).max() < 0.01  # every stance on the floor
    # a stair of 0.17 m a stride is beyond the gate: a new floor each time, not a drift to undo
    force, gyro, stance, truth, dt = _synthetic_walk(strides=6, turn_every=100, rise_m=0.17)
    stair = smooth(
        forward(force, gyro, dt, stance, stance, held_noise, rot0), force, gyro, dt, held_noise
    )
    assert stair.pos[-1, 2] == pytest.approx(6 * 0.17, abs=0.02)


def test_the_uncertainty_covers_a_noisy_simulated_walk():
    # white noise at the filter's own densities: the true horizontal position inside the 2σ
    # ellipse about 95 % of the time (seven walks, their pooled share)
    rate = 200.0
    acc_density, gyro_density = 0.05, np.radians(0.05)  # per √Hz, as _foot_noise says
    inside = []
    for seed in range(7):
        force, gyro, stance, truth, dt = _synthetic_walk(
            seed=seed,
            acc_noise_mps2=acc_density * np.sqrt(rate),
            gyro_noise_radps=gyro_density * np.sqrt(rate),
        )
        noise = _foot_noise(
            initial_sd=(1e-4,) * 3
            + (1e-2,) * 3
            + (np.radians(1.0),) * 2
            + (1e-4,)
            + (1e-3,) * 3
            + (1e-4,) * 3
        )
        result = smooth(
            forward(force, gyro, dt, stance, stance, noise, np.eye(3)), force, gyro, dt, noise
        )
        error = result.pos[:, :2] - truth[:, :2]
        inside.append(np.mean(np.all(np.abs(error) <= 2 * np.sqrt(result.pos_var[:, :2]), axis=1)))
    share = float(np.mean(inside))
    assert 0.80 < share < 0.99  # each axis within 2σ: 0.954² ≈ 0.91 if the covariance is right


def test_the_onset_rule_finds_the_stances_of_a_noisy_walk():
    from imuscope.core.ins.detectors import statistic
    from imuscope.core.ins.stance_threshold import choose_threshold

    force, gyro, stance, truth, dt = _synthetic_walk(
        seed=3, acc_noise_mps2=0.05, gyro_noise_radps=np.radians(0.5)
    )
    choice = choose_threshold("shoe", force, gyro, dt, _foot_noise(), 5, lambda still: np.eye(3))
    found = statistic("shoe", force, gyro, 5) < choice.threshold
    assert np.mean(found == stance) > 0.9
    assert choice.threshold not in (
        choice.grid[0],
        choice.grid[-1],
    )  # a minimum inside the grid, not an edge
    assert "stance-onset" in choice.summary()


def _simulated_walk(seed, calibrated_compass):
    from imuscope.core.simulator import ErrorModel, simulate

    iron = (
        {"hard_iron_gauss": (0, 0, 0), "soft_iron": ((1, 0, 0), (0, 1, 0), (0, 0, 1))}
        if calibrated_compass
        else {}
    )
    return simulate("walk", seed=seed, errors=ErrorModel(**iron))


def test_with_a_calibrated_compass_the_ins_heading_beats_smooth_on_the_simulated_walk():
    # the app's own simulated foot walk (gyro bias 0.04–0.06 °/s, compass delay, dropouts), its
    # compass calibrated: the default's heading is no worse than smooth's (0.3° against 0.65°)
    from imuscope.core.analysis.scoring import score_engine

    block = _simulated_walk(3, calibrated_compass=True)
    ins = score_engine(block, "ins", offline=True)
    assert ins.heading_rmse_deg <= score_engine(block, "smooth", offline=True).heading_rmse_deg
    assert ins.heading_rmse_deg < 1.0


def test_an_uncalibrated_compass_still_gives_the_ins_its_heading_and_a_warning():
    # seed 3's hard iron changes |B| by 13 % and the field's dip by ~10° between the walk out and
    # back; the gate took its reference dip from every sample, swings included (where the
    # accelerometer is no gravity), and so rejected every stance: no compass, the start heading a
    # sensor axis, 70° off. The stances' own dip passes them (out leg: the compass 36° off)
    from imuscope.core.fusion.registry import get_engine
    from imuscope.core.ins.engine import undisturbed_field
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.analysis.truth import attitude_errors_deg

    block = _simulated_walk(3, calibrated_compass=False)
    acc = block.acc_g * GRAVITY_MPS2
    assert (
        undisturbed_field(
            np.where(block.mag_valid[:, None], block.mag_gauss, np.nan), acc, block.time_s
        ).sum()
        > 50
    )
    engine = get_engine("ins", offline=True)
    results = process_block(block, engine=engine, offline=True)
    assert engine.choice["compass"]
    assert any("uncalibrated" in w for w in engine.choice_summary()["warnings"])
    heading = attitude_errors_deg(results.quat, block.true_quat)["heading"]
    assert np.sqrt(np.mean(heading[block.moving] ** 2)) < 40.0


def test_the_start_heading_comes_from_the_field_despite_compass_dropouts():
    from imuscope.core.ins.engine import initial_attitude

    acc = np.tile([0.0, 0.0, GRAVITY_MPS2], (10, 1))
    heading = np.radians(30.0)  # the sensor's y axis 30° east of north: the field seen turned back
    mag = np.tile([0.2 * np.sin(heading), 0.2 * np.cos(heading), -0.45], (10, 1))
    mag[3] = np.nan  # a dropout
    rot = initial_attitude(acc, mag)  # rows: E, N, U in the sensor frame
    north_in_world = rot @ (mag[0] / np.linalg.norm(mag[0]))
    assert abs(np.degrees(np.arctan2(north_in_world[0], north_in_world[1]))) < 1e-6
