"""Recognising a foot-mounted walk (imuscope.core.motion.gait) on the shared recordings, and the hint it gives.

x-io's walk is the one foot-mounted recording we have; every other shared recording (BROAD's
hand-held trials, VQF's and x-io's handling logs) and every simulator scenario must stay quiet —
a hint that fires on hand-held motion would push users to the wrong thresholds.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.fusion.inputs import nominal_interval_s
from imuscope.core.motion.gait import (
    MIN_STRIDES,
    Strides,
    find_strides,
    stances_seen,
    suggest_foot_preset,
)
from imuscope.core.logs import read_log
from imuscope.core.simulator import SCENARIOS, simulate
from imuscope.core.motion.zupt import ZUPT_PRESETS, StationaryDetector
from tests.support.data import need


def strides_of(block) -> Strides:
    return find_strides(block.time_s, block.acc_g, block.gyro_dps, nominal_interval_s(block.time_s))


def hint_for(block, preset: str):
    return suggest_foot_preset(
        block.time_s,
        block.acc_g,
        block.gyro_dps,
        nominal_interval_s(block.time_s),
        ZUPT_PRESETS[preset],
    )


@pytest.fixture(scope="module")
def walk():
    return read_log(need("xio-gait/short_walk.csv"))


def test_x_io_walk_is_a_walk_whose_stances_the_hand_detector_misses(walk):
    strides = strides_of(walk)
    # the walk has 16 swings (|gyro| rising past 200 °/s at least 0.5 s apart, 1.10–1.31 s apart)
    assert 14 <= len(strides) <= 18
    assert strides.cadence_cv < 0.1
    assert np.all(strides.end_s > strides.start_s) and np.all(np.diff(strides.start_s) > 0.5)
    dt = nominal_interval_s(walk.time_s)
    hand = StationaryDetector(ZUPT_PRESETS["hand"]).detect(walk.acc_g, walk.gyro_dps, dt)
    foot = StationaryDetector(ZUPT_PRESETS["foot"]).detect(walk.acc_g, walk.gyro_dps, dt)
    assert stances_seen(strides, walk.time_s, foot) == len(strides) - 1
    assert stances_seen(strides, walk.time_s, hand) <= 2
    assert "foot-mounted walk" in hint_for(walk, "hand")
    assert hint_for(walk, "foot") is None  # that detector already sees every stance


HAND_HELD = [
    "xio-fusion/sensor_data.csv",
    "vqf/imu_data.npz",
    "broad/24_disturbed_tapping_A.mat",
    "broad/09_undisturbed_fast_rotation_with_breaks_B.mat",
    "broad/16_undisturbed_fast_translation_B.mat",
    "broad/21_undisturbed_fast_combined.mat",
]


@pytest.mark.parametrize("relative", HAND_HELD)
def test_hand_held_recordings_get_no_hint(relative):
    block = read_log(need(relative))
    assert not strides_of(block).is_walk
    assert hint_for(block, "hand") is None


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_simulator_scenarios_get_no_hint(scenario):
    assert hint_for(simulate(scenario, duration_s=60.0, seed=0), "hand") is None


def test_a_steady_cadence_is_needed():
    steady = np.arange(MIN_STRIDES) * 1.1
    assert Strides(steady, steady + 0.6).is_walk
    assert not Strides(steady[:-1], steady[:-1] + 0.6).is_walk  # too few
    rng = np.random.default_rng(0)
    irregular = np.cumsum(rng.uniform(0.4, 2.5, MIN_STRIDES * 2))  # tapping, handling
    assert not Strides(irregular, irregular + 0.3).is_walk


def test_process_prints_the_hint_and_not_with_the_foot_preset(walk, tmp_path, capsys):
    path, out = need("xio-gait/short_walk.csv"), tmp_path / "walk.csv"
    # the hand detector asked for (the automatic one runs the INS on a walk: nothing to advise)
    assert main(["process", str(path), "--out", str(out), "--json", "--zupt-preset", "hand"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["zupt_preset"] == "hand" and "--zupt-preset foot" in summary["hint"]
    assert main(["process", str(path), "--out", str(out), "--zupt-preset", "hand"]) == 0
    assert "hint: " in capsys.readouterr().err
    assert main(["process", str(path), "--out", str(out), "--zupt-preset", "foot", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["zupt_preset"] == "foot" and summary["hint"] is None


def test_the_gait_of_a_simulated_walk_is_its_truths():
    from imuscope.core.motion.gait import stride_lengths_m, walk_gait
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.motion.zupt import with_zupt_preset

    block = simulate(
        "walk", duration_s=30.0, seed=2
    )  # 1.4 m strides every 1.1 s, with a pause and a turn
    results = process_block(
        block, engine="smooth", offline=True, profile=with_zupt_preset(None, "foot")
    )
    gait = walk_gait(block, results)
    strides = strides_of(block)
    truth = stride_lengths_m(strides, block.time_s, block.true_pos_m)
    assert gait.strides == len(strides) >= MIN_STRIDES
    assert gait.stride_length_m == pytest.approx(
        truth.mean(), abs=0.02
    ) and truth.mean() == pytest.approx(1.4, abs=0.02)
    assert gait.cadence_strides_per_min == pytest.approx(
        60 / 1.1, abs=0.5
    )  # the pause does not move it
    assert 0.3 < gait.swing_time_s < gait.stride_time_s


@pytest.mark.parametrize("relative", HAND_HELD)
def test_hand_held_recordings_have_no_gait(relative):
    assert not strides_of(read_log(need(relative))).is_gait


def test_a_gait_allows_pauses_but_not_an_irregular_rhythm():
    steady = np.arange(12) * 1.1
    paused = np.concatenate([steady[:6], steady[6:] + 1.8])  # a turn mid-walk: one stride of 2.9 s
    assert Strides(paused, paused + 0.5).is_gait and not Strides(paused, paused + 0.5).is_walk
    rng = np.random.default_rng(1)
    irregular = np.cumsum(rng.uniform(0.4, 2.5, 20))
    assert not Strides(irregular, irregular + 0.3).is_gait


def test_process_reports_the_gait_of_the_x_io_walk(walk, tmp_path, capsys):
    path, out = need("xio-gait/short_walk.csv"), tmp_path / "walk.csv"
    assert main(["process", str(path), "--out", str(out), "--zupt-preset", "foot", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    gait = summary["gait"]
    assert (
        14 <= gait["strides"] <= 18 and 50 <= gait["cadence_strides_per_min"] <= 54
    )  # 1.10–1.31 s a stride
    # the strides cover the walk: their lengths add up to nearly its path on the ground
    assert (
        0.9
        < gait["strides"] * gait["stride_length_m"] / summary["trajectory"]["path_horizontal_m"]
        <= 1.0
    )
    assert main(["process", str(path), "--out", str(out), "--zupt-preset", "foot"]) == 0
    assert "  gait: " in capsys.readouterr().err
    hand_held = need("broad/21_undisturbed_fast_combined.mat")
    assert main(["process", str(hand_held), "--out", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["gait"] is None


def test_the_report_of_a_walk_has_its_gait(tmp_path):
    path, out = need("xio-gait/short_walk.csv"), tmp_path / "walk.html"
    assert (
        main(["report", str(path), "--out", str(out), "--zupt-preset", "foot", "--no-scores"]) == 0
    )
    page = out.read_text(encoding="utf-8")
    assert "<h2>Gait</h2>" in page and " strides/min" in page


def test_process_writes_the_walks_strides_one_a_row(tmp_path, capsys):
    import csv

    path, out = need("xio-gait/short_walk.csv"), tmp_path / "walk-results.csv"
    assert (
        main(
            [
                "process",
                str(path),
                "--out",
                str(out),
                "--zupt-preset",
                "foot",
                "--strides",
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    strides_file = tmp_path / "walk-results-strides.csv"
    assert summary["strides_file"] == str(strides_file)
    with open(strides_file, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == summary["gait"]["strides"]
    lengths = np.array([float(r["length_m"]) for r in rows])
    assert lengths.mean() == pytest.approx(summary["gait"]["stride_length_m"], rel=1e-6)
    east, north = (np.array([float(r[k]) for r in rows]) for k in ("east_m", "north_m"))
    np.testing.assert_allclose(np.hypot(east, north), lengths, atol=2e-6)
    assert all(
        float(r["landing_s"]) - float(r["lift_off_s"])
        == pytest.approx(float(r["swing_s"]), abs=2e-6)
        for r in rows
    )
    assert rows[-1]["period_s"] == "" and float(rows[0]["period_s"]) == pytest.approx(
        float(rows[1]["lift_off_s"]) - float(rows[0]["lift_off_s"]), abs=2e-6
    )
    hand_held = need("broad/21_undisturbed_fast_combined.mat")  # not a walk: the header alone
    assert main(["process", str(hand_held), "--out", str(tmp_path / "b.csv.gz"), "--strides"]) == 0
    assert (tmp_path / "b-strides.csv").read_text().splitlines() == [
        "stride,lift_off_s,landing_s,swing_s,period_s,length_m,east_m,north_m,up_m"
    ]
