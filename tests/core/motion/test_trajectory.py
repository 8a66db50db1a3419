"""The trajectory's summary (``imuscope.core.motion.distance``): path length, where it ended against its start,
top speed — against closed-form motion, in ``imuscope process`` and in the range panel."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory


def test_a_circle_walked_once_is_its_circumference_and_closes_on_itself():
    radius_m, period_s, n = 2.0, 20.0, 20001
    t = np.linspace(0.0, period_s, n)
    angle = 2 * np.pi * t / period_s
    bob = 0.05 * np.sin(8 * angle)  # a vertical bob, as a foot or a hand adds
    pos = np.column_stack([radius_m * np.cos(angle), radius_m * np.sin(angle), bob])
    speed = 2 * np.pi * radius_m / period_s
    vel = np.column_stack([-speed * np.sin(angle), speed * np.cos(angle), np.gradient(bob, t)])
    summary = summarise_trajectory(t, pos, vel)
    circumference = 2 * np.pi * radius_m
    assert summary.path_horizontal_m == pytest.approx(circumference, rel=1e-6)
    assert summary.path_m > summary.path_horizontal_m  # the bob adds path, not ground
    assert summary.path_m == pytest.approx(
        np.trapezoid(np.linalg.norm(vel, axis=1), t), rel=1e-6
    )  # ∫|v| dt
    assert summary.end_to_start_m < 1e-9 and summary.closure_share < 1e-9
    assert summary.top_speed_mps == pytest.approx(
        np.hypot(speed, 8 * 2 * np.pi / period_s * 0.05), rel=1e-6
    )
    assert summary.duration_s == period_s


def test_a_climb_goes_nowhere_on_the_ground_and_a_gap_is_skipped():
    t = np.arange(0.0, 10.0, 0.01)
    pos = np.column_stack([np.zeros_like(t), np.full_like(t, 3.0), 0.3 * t])
    pos[400:410] = np.nan  # a stretch without an estimate
    summary = summarise_trajectory(t, pos, np.tile([0.0, 0.0, 0.3], (len(t), 1)))
    assert summary.path_horizontal_m == 0 and summary.end_to_start_horizontal_m == 0
    assert summary.path_m == pytest.approx(0.3 * t[-1]) and summary.rise_m == pytest.approx(
        0.3 * t[-1]
    )
    assert summary.closure_share == pytest.approx(1.0)  # a straight line ends a path's length away
    assert describe_trajectory(summary) == (
        "path 3 m (0 m on the ground) · ends 3 m from its start "
        "(100 % of the path) · top speed 0.3 m/s"
    )


def test_a_still_position_says_so():
    t = np.arange(0.0, 1.0, 0.01)
    summary = summarise_trajectory(t, np.ones((len(t), 3)), np.zeros((len(t), 3)))
    assert summary.path_m == 0 and np.isnan(summary.closure_share)
    assert describe_trajectory(summary) == "the position did not move"


def test_process_reports_the_walks_path_and_how_far_from_its_start_it_ended(tmp_path, capsys):
    from tests.support.data import need
    from imuscope.core.logs import open_log

    walk = need("xio-gait/short_walk.csv")
    out = tmp_path / "walk.csv"
    assert (
        main(
            [
                "process",
                str(walk),
                "--out",
                str(out),
                "--engine",
                "fusion",
                "--offline",
                "--zupt-preset",
                "foot",
                "--json",
            ]
        )
        == 0
    )
    trajectory = json.loads(capsys.readouterr().out)["trajectory"]
    rows = np.loadtxt(out, delimiter=",", skiprows=1, usecols=range(15))
    pos = rows[:, 11:14]
    assert trajectory["path_m"] == pytest.approx(
        np.linalg.norm(np.diff(pos, axis=0), axis=1).sum(), rel=1e-5
    )
    assert trajectory["end_to_start_m"] == pytest.approx(np.linalg.norm(pos[-1] - pos[0]), abs=1e-6)
    assert 20 < trajectory["path_horizontal_m"] < trajectory["path_m"]  # tens of metres of strides
    assert (
        trajectory["closure_share"] < 0.005
    )  # x-io's tracker closes to 82 mm: 0.35 % of this path
    assert trajectory["duration_s"] == pytest.approx(open_log(walk).read_all().duration_s, abs=0.01)
    # without --json it says it in words
    assert (
        main(
            [
                "process",
                str(walk),
                "--out",
                str(out),
                "--engine",
                "fusion",
                "--offline",
                "--zupt-preset",
                "foot",
            ]
        )
        == 0
    )
    assert "m from its start" in capsys.readouterr().err
