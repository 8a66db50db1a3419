"""Gravity removal, integration against closed-form motion, the live pipeline = the batch one."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.core.frames import quat_from_axis_angle
from imuscope.core.motion.integration import (
    TrapezoidIntegrator,
    integrate_trapezoid,
    linear_acceleration_enu,
    report_position_update,
)
from imuscope.core.motion.pipeline import LivePipeline, process_block
from imuscope.core.logs.results import Results
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock
from imuscope.core.simulator import Simulator, simulate


def test_trapezoid_matches_closed_form_sinusoid_with_irregular_dt():
    # x(t) = sin(ωt): integrating a = −ω² sin(ωt) twice from v0 = ω gives back sin(ωt)
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.002, 0.006, 5000))
    t -= t[0]
    w = 2.0
    acc = np.column_stack([-w * w * np.sin(w * t), np.zeros_like(t), np.full_like(t, 0.3)])
    dt = np.diff(t, prepend=t[0])
    v = integrate_trapezoid(acc, dt, initial=[w, 0.0, 0.0])
    p = integrate_trapezoid(v, dt)
    expected = np.column_stack([np.sin(w * t), np.zeros_like(t), 0.15 * t * t])
    # trapezoid: O(Δt²) per unit time; over 20 s at Δt ≤ 6 ms and ω = 2 rad/s that is < 0.5 mm
    assert np.abs(p - expected).max() < 5e-4
    # the rectangle rule (v += a·Δt; p += v·Δt) on the same data is far worse
    v_rect = np.array([w, 0.0, 0.0]) + np.cumsum(acc * dt[:, None], axis=0)
    p_rect = np.cumsum(v_rect * dt[:, None], axis=0)
    assert np.abs(p_rect - expected).max() > 10 * np.abs(p - expected).max()


def test_trapezoid_is_exact_for_constant_acceleration_and_blocks_equal_batch():
    t = np.arange(1000) * 0.004
    a = np.tile([0.5, -1.0, 2.0], (1000, 1))
    dt = np.diff(t, prepend=t[0])
    v = integrate_trapezoid(a, dt)
    np.testing.assert_allclose(
        integrate_trapezoid(v, dt), 0.5 * np.outer(t * t, [0.5, -1.0, 2.0]), atol=1e-9
    )
    integ = TrapezoidIntegrator()
    pieces = np.concatenate(
        [integ.integrate(a[i : i + 77], dt[i : i + 77]) for i in range(0, 1000, 77)]
    )
    np.testing.assert_allclose(pieces, v, atol=1e-12)


def test_report_position_update_is_wrong_by_a_factor_of_one_over_dt():
    # 1 m/s² for 1 s: x = 0.5 m. The report's p += v (no ·Δt) gives 0.5 m / Δt.
    dt_ms = 4.0
    a = np.tile([1.0, 0.0, 0.0], (250, 1))
    printed = report_position_update(a, dt_ms)[-1, 0]
    ours = integrate_trapezoid(
        integrate_trapezoid(a, np.full(250, dt_ms / 1000)), np.full(250, dt_ms / 1000)
    )[-1, 0]
    assert ours == pytest.approx(0.5 * (249 * 0.004) ** 2, rel=1e-9)
    assert printed == pytest.approx(ours * 1000 / dt_ms, rel=0.02)


def test_linear_acceleration_is_zero_for_any_still_attitude():
    rng = np.random.default_rng(1)
    q = quat_from_axis_angle(rng.normal(size=(100, 3)), rng.uniform(0, np.pi, 100))
    from imuscope.core.frames import quat_rotate_inverse

    acc = quat_rotate_inverse(q, np.array([0.0, 0.0, 1.0]))
    assert np.abs(linear_acceleration_enu(q, acc)).max() < 1e-12
    # 0.5 g of real acceleration along world East shows as 0.5 g East
    acc2 = quat_rotate_inverse(q, np.array([0.5, 0.0, 1.0]))
    np.testing.assert_allclose(
        linear_acceleration_enu(q, acc2), np.tile([0.5 * GRAVITY_MPS2, 0, 0], (100, 1)), atol=1e-12
    )


REST_S = 1.0


def constant_acceleration_block(n=2500, dt=0.004, acc_east_g=0.02):
    """Level device, sensor x East, at rest for 1 s (the report initialises at rest), then
    accelerating East at a constant rate: closed-form position 0.5·a·(t − 1 s)²."""
    t = np.arange(n) * dt
    acc = np.tile([0.0, 0.0, 1.0], (n, 1))
    acc[t >= REST_S, 0] = acc_east_g
    mag = np.tile([0.0, 0.2, -0.45], (n, 1))  # North along sensor y: ENU yaw 0
    return SampleBlock(time_s=t, acc_g=acc, gyro_dps=np.zeros((n, 3)), mag_gauss=mag)


def test_pipeline_position_matches_closed_form_motion():
    block = constant_acceleration_block()
    res = process_block(block, engine="seed", zupt=False)
    t = block.time_s
    a = 0.02 * GRAVITY_MPS2
    # the trapezoid meets the step in acceleration half a sample early: ½·a·Δt·(T − 1 s) extra at most
    expected = 0.5 * a * np.clip(t - REST_S, 0, None) ** 2
    slack = 1.01 * 0.5 * a * 0.004 * (t[-1] - REST_S)
    assert abs(res.pos_m[-1, 0] - expected[-1]) <= slack
    assert expected[-1] > 50 * slack
    assert np.abs(res.pos_m[:, 1:]).max() < 1e-9


def test_zupt_keeps_position_still_at_rest_and_plain_integration_creeps():
    block = simulate("rest", duration_s=20, seed=3, sample_interval_ms=4)
    with_zupt = process_block(block, engine="tuned")
    without = process_block(block, engine="tuned", zupt=False)
    assert with_zupt.stationary[50:].all()
    assert np.linalg.norm(with_zupt.pos_m[-1]) < 1e-3  # before the detector settles (0.1 s) at most
    assert np.linalg.norm(with_zupt.pos_m[-1] - with_zupt.pos_m[100]) == 0.0  # no creep at all
    assert np.linalg.norm(without.pos_m[-1]) > 0.05


def test_live_pipeline_equals_batch_and_resumes_from_state():
    sim = Simulator("walk", seed=2, sample_interval_ms=4)
    block = sim.generate(0, 20)
    for engine in ("tuned", "seed"):
        batch = process_block(block, engine=engine)
        live = LivePipeline(engine=engine)
        parts = []
        for i, start in enumerate(range(0, len(block), 333)):
            parts.append(live.process(block[start : start + 333]))
            if i == 5:
                state = json.loads(json.dumps(live.get_state()))
                live = LivePipeline(engine=engine)
                live.set_state(state)
        parts.append(live.flush())
        streamed = Results.concat(parts)
        assert len(streamed) == len(batch), engine
        np.testing.assert_allclose(streamed.time_s, batch.time_s)
        np.testing.assert_allclose(streamed.quat, batch.quat, atol=1e-9)
        np.testing.assert_allclose(streamed.pos_m, batch.pos_m, atol=1e-6)
        assert (streamed.stationary == batch.stationary).all()


@pytest.mark.parametrize("engine", ["tuned", "smooth", "fusion", "seed", "seed-compass"])
def test_reusing_the_engines_inputs_gives_the_same_motion_as_preparing_them_again(engine):
    """The pipeline takes Δt, gyro and accelerometer from the engine when it kept them; on a log
    with lost packets, bridged readings and jittered timestamps that must change nothing."""
    from dataclasses import replace

    from imuscope.core.fusion import get_engine

    block = simulate("walk", duration_s=12, seed=5, sample_interval_ms=4)
    rng = np.random.default_rng(5)
    keep = rng.random(len(block)) > 0.02  # 2 % of the samples lost
    block = block.take(np.flatnonzero(keep))
    block = replace(block, time_s=block.time_s + rng.uniform(-4e-4, 4e-4, len(block)))
    gyro_dps = block.gyro_dps.copy()
    gyro_dps[rng.random(len(block)) < 0.01] = np.nan  # readings to bridge
    block = replace(block, gyro_dps=gyro_dps)

    class Forgetful(type(get_engine(engine))):
        def process(self, sample_block):
            return replace(super().process(sample_block), inputs=None)

    assert get_engine(engine).process(block).inputs is not None  # the engine does keep them
    kept = process_block(block, engine=get_engine(engine))
    prepared = process_block(block, engine=Forgetful())
    for field in ("lin_acc_mps2", "vel_mps", "pos_m", "stationary"):
        np.testing.assert_array_equal(getattr(kept, field), getattr(prepared, field), err_msg=field)
    assert np.abs(kept.pos_m).max() > 0.1  # it moved: the comparison is not of zeros


def test_live_pipeline_refuses_offline_engines_and_resets_position():
    with pytest.raises(ValueError, match="whole recording"):
        LivePipeline(engine="smooth")
    block = constant_acceleration_block(n=1000)
    live = LivePipeline(engine="seed", zupt=False)
    first = live.process(block[:600])
    assert first.pos_m[-1, 0] > 1e-3
    live.reset_position()
    second = live.process(block[600:])
    # from the origin, at rest: the first step only moves by ½·a·Δt²-scale amounts
    assert abs(second.pos_m[0, 0]) < 1e-4
    assert second.pos_m[-1, 0] < first.pos_m[-1, 0] + 0.5 * 0.02 * GRAVITY_MPS2 * 1.6**2


def test_offline_zupt_removes_a_linear_velocity_drift_per_segment():
    # rest 1 s, a 2 s move up (z = 0.5·(1 − cos(πτ/2)) m, ends at rest), rest 1 s, and again;
    # (vertical, so the detector's |acc| test sees it); the accelerometer has a 0.005 g bias along z that the initial rest does not reveal
    # (it starts after the initialisation): a linear velocity drift inside each motion segment
    dt = 0.004
    t = np.arange(int(7.0 / dt)) * dt
    acc_x = np.zeros_like(t)
    truth = np.zeros_like(t)
    for start in (1.0, 4.0):
        tau = t - start
        inside = (tau >= 0) & (tau < 2.0)
        acc_x[inside] = 0.5 * (np.pi / 2) ** 2 * np.cos(np.pi * tau[inside] / 2) / GRAVITY_MPS2
        truth += np.where(
            tau >= 2.0, 1.0, np.where(inside, 0.5 * (1 - np.cos(np.pi * tau / 2)), 0.0)
        )
    acc = np.column_stack([np.zeros_like(t), np.zeros_like(t), 1.0 + acc_x])
    acc[t >= 0.5, 2] += 0.005
    mag = np.tile([0.0, 0.2, -0.45], (len(t), 1))
    block = SampleBlock(time_s=t, acc_g=acc, gyro_dps=np.zeros((len(t), 3)), mag_gauss=mag)
    profile = {"zupt": {"acc_tolerance_g": 0.008, "gyro_threshold_dps": 1.0, "window_s": 0.15}}
    live = process_block(block, engine="seed", profile=profile)
    offline = process_block(block, engine="seed", profile=profile, offline=True)
    err_live = abs(live.pos_m[-1, 2] - truth[-1])
    err_offline = abs(offline.pos_m[-1, 2] - truth[-1])
    # live: ½·0.049 m/s²·(2 s)² per segment ≈ 0.1 m each; offline: the drift is linear, so removed
    assert err_live > 0.1
    assert err_offline < 0.1 * err_live


def test_profile_from_log_header_is_applied():
    block = constant_acceleration_block(n=300)
    biased = SampleBlock(
        time_s=block.time_s,
        acc_g=block.acc_g,
        gyro_dps=block.gyro_dps + [0.0, 0.0, 5.0],
        mag_gauss=block.mag_gauss,
    )
    plain = process_block(biased, engine="seed", zupt=False)
    corrected = process_block(
        biased, engine="seed", zupt=False, profile={"gyro": {"offsets_dps": [0.0, 0.0, 5.0]}}
    )
    from imuscope.core.frames import quat_angle_deg

    assert quat_angle_deg(plain.quat[-10], plain.quat[10]) > 3.0
    assert quat_angle_deg(corrected.quat[-10], corrected.quat[10]) < 1e-9


@pytest.mark.parametrize("zupt", [True, False])
def test_the_motion_step_in_blocks_is_the_motion_step_at_once(zupt):
    """The one motion step serves the batch pipeline (a whole run at once) and the streaming one
    (block after block on the same state objects): the same rest flags and accelerations bit for
    bit, the same velocity and position to the last bits of a running sum's rounding."""
    from imuscope.core.fusion.inputs import InputState, nominal_interval_s
    from imuscope.core.motion.integration import TrapezoidIntegrator
    from imuscope.core.motion.pipeline import motion_step
    from imuscope.core.motion.zupt import CausalZupt, StationaryDetector, ZuptParams

    block = simulate("walk", duration_s=30, seed=4, sample_interval_ms=4)
    quat = process_block(block, engine="tuned").quat
    interval = nominal_interval_s(block.time_s)
    inputs = InputState(interval).prepare(block, need_mag=False)

    def run(bounds):
        state = StationaryDetector(ZuptParams(), interval), CausalZupt(), TrapezoidIntegrator()
        parts = [
            motion_step(
                quat[a:b],
                None,
                inputs.acc_g[a:b],
                inputs.gyro_dps[a:b],
                inputs.dt_s[a:b],
                zupt,
                *state,
                interval,
            )
            for a, b in bounds
        ]
        return [np.concatenate(column) for column in zip(*parts)]

    whole = run([(0, len(block))])
    blocks = run([(a, min(a + 611, len(block))) for a in range(0, len(block), 611)])
    for name, at_once, in_blocks in zip(("lin", "stationary"), whole, blocks):
        np.testing.assert_array_equal(in_blocks, at_once, err_msg=name)
    for name, at_once, in_blocks in zip(("velocity", "position"), whole[2:], blocks[2:]):
        np.testing.assert_allclose(in_blocks, at_once, rtol=0, atol=1e-9, err_msg=name)  # m/s, m
    lin, stationary, velocity, position = whole
    assert stationary.any() == zupt and (~stationary).any()  # at rest and walking, with ZUPT
    assert np.abs(position).max() > 0.5  # it moved: not a comparison of zeros
