"""The 1056's 16-bit millisecond counter becomes a monotonic timeline across wraps and replugs."""

import numpy as np

from core.timebase import COUNTER_MODULUS_MS, CounterTimeline, wrap_counter_ms


def test_counter_wrap_is_unwrapped():
    true_ms = np.arange(60_000, 200_000, 8)  # crosses two wraps
    counters = true_ms % COUNTER_MODULUS_MS
    timeline = CounterTimeline()
    times = timeline.advance_many(counters)
    np.testing.assert_allclose(times, (true_ms - true_ms[0]) / 1000.0)
    assert np.all(np.diff(times) > 0)


def test_scalar_and_vector_agree_across_chunks():
    counters = wrap_counter_ms(np.arange(1, 40_000) * 0.004 + 65.0)
    scalar = CounterTimeline()
    expected = np.array([scalar.advance(c) for c in counters])
    chunked = CounterTimeline()
    parts = [chunked.advance_many(chunk) for chunk in np.array_split(counters, 7)]
    np.testing.assert_allclose(np.concatenate(parts), expected)


def test_replug_restart_keeps_time_going_forward():
    timeline = CounterTimeline()
    before = timeline.advance_many([65_000, 65_500, 200])  # wraps once
    timeline.rebase(gap_s=0.5)
    after = timeline.advance_many([0, 8, 16])  # the counter restarts after a replug
    assert after[0] >= before[-1] + 0.5
    assert np.all(np.diff(np.concatenate([before, after])) > 0)
