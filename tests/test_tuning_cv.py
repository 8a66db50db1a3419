"""The cross-validation of benchmarks/bench_tuning_cv.py: each trial is scored with the value
chosen on the others, never with one chosen on itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def test_each_trial_is_scored_with_the_value_the_others_chose(monkeypatch):
    monkeypatch.syspath_prepend(str(REPO / "benchmarks"))
    from bench_tuning_cv import leave_one_out

    # value 0 is best on trials 0 and 1, value 1 only on trial 2 (by a lot)
    table = np.array([[1.0, 2.0], [1.0, 2.0], [9.0, 0.5]])
    held_out, picks = leave_one_out(table)
    # without trial 2 the others pick 0; without trial 0 (or 1) the means are 5.0 vs 1.25: they pick 1
    assert picks == [1, 1, 0]
    np.testing.assert_array_equal(held_out, [2.0, 2.0, 9.0])
    assert held_out.mean() > table.min(axis=1).mean()  # never better than the oracle
