"""A silence in the stream (cable out, lost packets) restarts the estimation instead of bridging it."""

import numpy as np
import pytest

import imuscope.core.motion.pipeline as pipeline
from imuscope.core.frames import quat_angle_deg
from imuscope.core.motion.pipeline import LivePipeline, process_block, stream_segments
from imuscope.core.simulator import ErrorModel, simulate


def figure8_with_a_silence():
    """A figure-eight with the 2 s from 8 to 10 s missing: the device kept moving meanwhile."""
    block = simulate(
        "figure8", seed=3, errors=ErrorModel(hard_iron_gauss=(0, 0, 0), soft_iron=None)
    )
    keep = (block.time_s < 8.0) | (block.time_s >= 10.0)
    return block.take(keep)


def after_gap_error(results, block):
    window = (block.time_s >= 11.0) & (block.time_s < 13.0)
    return (
        float(np.max(quat_angle_deg(results.quat[window], block.true_quat[window]))),
        float(np.max(np.linalg.norm(results.vel_mps[window], axis=1))),
    )


def test_stream_segments_split_only_at_long_silences():
    t = np.array([0.0, 0.004, 0.008, 0.5, 0.504, 0.6, 2.0])
    assert [(s.start, s.stop) for s in stream_segments(t)] == [(0, 3), (3, 6), (6, 7)]


def test_a_silence_restarts_attitude_and_velocity_and_keeps_the_position(monkeypatch):
    block = figure8_with_a_silence()
    results = process_block(block, engine="default")
    attitude_deg, speed = after_gap_error(results, block)
    # restarted mid-motion, the attitude settles within ~10° (measured 8.5°) and the speed stays sane
    assert attitude_deg < 12.0 and speed < 4.0, (attitude_deg, speed)
    gap = np.flatnonzero(np.diff(block.time_s) > 1.0)[0]
    assert (
        np.linalg.norm(results.pos_m[gap + 1] - results.pos_m[gap]) < 0.05
    )  # no jump: it carries on
    assert np.linalg.norm(results.vel_mps[gap + 1]) < 0.1  # restarts from rest

    # the same log bridged across the silence: the last rates integrated for 2 s go badly wrong
    monkeypatch.setattr(pipeline, "silence_s", lambda interval_s: 1e9)
    bridged_deg, bridged_speed = after_gap_error(process_block(block, engine="default"), block)
    assert bridged_deg > 40.0 and bridged_speed > 10.0, (
        bridged_deg,
        bridged_speed,
    )  # measured 89°, 42 m/s


@pytest.mark.parametrize("engine", ["default", "seed"])
def test_live_and_batch_agree_across_a_silence(engine):
    block = figure8_with_a_silence()
    batch = process_block(block, engine=engine)
    live = LivePipeline(engine=engine)
    parts = [live.process(block.take(slice(i, i + 37))) for i in range(0, len(block), 37)]
    parts.append(live.flush())
    streamed = type(batch).concat(parts)
    assert len(streamed) == len(block)
    assert np.max(quat_angle_deg(streamed.quat, batch.quat)) < 1e-3
    np.testing.assert_allclose(streamed.pos_m, batch.pos_m, atol=1e-6)


def test_a_slow_data_interval_is_not_a_silence_but_a_real_one_still_is():
    from imuscope.core.devices.interval import DataIntervalAverager

    events = DataIntervalAverager(1000).process(
        simulate("figure8", seed=3)
    )  # the 1056's slowest: 1 a second
    assert len(events) > 10 and len(stream_segments(events.time_s)) == 1
    batch = process_block(events, engine="default")
    for interval_s in (None, 1.0):  # taken from the samples, or given by the device
        live = LivePipeline(engine="default", interval_s=interval_s)
        restarts = []
        set_state = live.engine.set_state
        live.engine.set_state = lambda state: (restarts.append(state), set_state(state))
        parts = [
            live.process(events.take(slice(i, i + 1))) for i in range(len(events))
        ]  # one event a pull
        parts.append(live.flush())
        streamed = type(batch).concat(parts)
        assert restarts == [], interval_s  # the estimation carried on from event to event
        assert len(streamed) == len(events)
        assert np.max(quat_angle_deg(streamed.quat, batch.quat)) < 1e-3
    # five seconds without an event is a silence at that interval too
    holey = events.take((events.time_s < 10.0) | (events.time_s > 15.0))
    assert len(stream_segments(holey.time_s)) == 2
