"""The 1056's 16-bit millisecond counter becomes a monotonic timeline across wraps and replugs."""

import numpy as np
import pytest

from imuscope.core.timebase import COUNTER_MODULUS_MS, CounterTimeline, wrap_counter_ms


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


def test_the_longest_silence_is_found_and_short_steps_are_none():
    from imuscope.core.timebase import longest_silence

    time_s = np.concatenate([np.arange(0, 10, 0.004), np.arange(10.3, 11, 0.004)])
    length_s, after_s = longest_silence(time_s, 0.004)
    assert length_s == pytest.approx(0.304) and after_s == pytest.approx(9.996)
    assert longest_silence(time_s[:2000], 0.004) is None
    # one event a second is a slow data interval, not a silence; four seconds between them is
    assert longest_silence(np.array([0.0, 1.0, 2.0, 3.0]), 1.0) is None
    assert longest_silence(np.array([0.0, 1.0, 5.0]), 1.0) == (4.0, 1.0)
