"""Each engine's mean over several logs (``imuscope.core.analysis.scoring.mean_scores`` / ``mean_engine_scores``):
an error over the logs that have its reference, where the trajectory ended over every log."""

from __future__ import annotations

import math

import pytest

from imuscope.core.analysis.scoring import EngineScore, mean_engine_scores, mean_scores
from imuscope.core.motion.distance import TrajectorySummary

NAN = float("nan")


def _score(engine, total, end_to_start, speed, detector=""):
    trajectory = TrajectorySummary(10.0, 9.0, end_to_start, end_to_start, 0.0, 1.5, 60.0)
    return EngineScore(engine, True, total, total, 0.1, NAN, NAN, trajectory, speed, detector)


def test_an_error_is_averaged_over_the_logs_that_have_it_and_the_trajectory_over_every_log():
    with_reference = [_score("vqf", 2.0, 0.5, 1e6), _score("seed", 8.0, 3.0, 2e6)]
    without = [_score("vqf", NAN, 1.5, 3e6), _score("seed", NAN, 5.0, 4e6)]
    rows = mean_engine_scores([with_reference, without])
    assert [r.engine for r in rows] == ["vqf", "seed"]
    vqf = rows[0]
    assert vqf.total_rmse_deg == 2.0  # the one log with a reference
    assert vqf.trajectory.end_to_start_m == pytest.approx(
        1.0
    ) and vqf.samples_per_cpu_s == pytest.approx(2e6)
    assert math.isnan(vqf.position_rmse_m)  # neither log has a reference position
    means = mean_scores([with_reference, without])
    assert means["seed"]["total_rmse_deg"] == 8.0 and means["seed"]["total_rmse_deg_logs"] == 1
    assert means["seed"]["logs"] == 2


def test_rows_of_a_sweep_are_told_apart_by_their_detector():
    rows = mean_engine_scores(
        [
            [
                _score("smooth", 1.0, 0.2, 1e6, "hand:gyro_threshold_dps=4"),
                _score("smooth", 3.0, 0.4, 1e6, "hand:gyro_threshold_dps=8"),
            ]
        ]
    )
    assert [(r.label, r.total_rmse_deg) for r in rows] == [
        ("smooth [hand:gyro_threshold_dps=4]", 1.0),
        ("smooth [hand:gyro_threshold_dps=8]", 3.0),
    ]
