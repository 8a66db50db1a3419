"""``imuscope score``: every engine on logs, scored against their reference — checked against an
independent computation of the same figures, and on BROAD against the benchmark's own scoring."""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imuscope.app.cli import main
from imuscope.core.frames import quat_scipy_xyzw
from imuscope.core.logs import CsvV1Writer, open_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.simulator import simulate

REPO = Path(__file__).resolve().parents[3]


def _rotation_rmse_deg(q_est, q_ref, where) -> float:
    """RMSE of the angle between estimate and reference, through scipy (not imuscope.core.analysis.truth)."""
    angles = (
        Rotation.from_quat(quat_scipy_xyzw(q_est))
        * Rotation.from_quat(quat_scipy_xyzw(q_ref)).inv()
    ).magnitude()
    return float(np.sqrt(np.mean(np.rad2deg(angles[where]) ** 2)))


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A folder with two simulated recordings (truth included), one without a reference, and a README."""
    folder = tmp_path_factory.mktemp("trials")
    for name, scenario, seed in (("a-figure8.csv", "figure8", 1), ("b-rotate.csv", "rotate", 2)):
        with CsvV1Writer(
            folder / name, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}
        ) as writer:
            writer.write(simulate(scenario, duration_s=20.0, seed=seed))
    bare = replace(
        simulate("walk", duration_s=20.0, seed=3), true_quat=None, true_pos_m=None, moving=None
    )
    with CsvV1Writer(
        folder / "c-walk-no-reference.csv", {"device": "PhidgetSpatial 3/3/3 1056"}
    ) as writer:
        writer.write(bare)
    (folder / "README.txt").write_text("notes about the trials\n")
    return folder


def test_each_log_and_engine_is_scored_as_an_independent_computation_finds(logs, tmp_path, capsys):
    out = tmp_path / "scores.csv"
    assert main(["score", str(logs), "--engines", "tuned,seed", "--json", "--csv", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [Path(r["log"]).name for r in report["logs"]] == [
        "a-figure8.csv",
        "b-rotate.csv",
        "c-walk-no-reference.csv",
    ]
    for record in report["logs"][:2]:
        block = open_log(record["log"]).read_all()
        for score in record["scores"]:
            results = process_block(block, engine=score["engine"])
            where = block.moving if block.moving is not None else np.ones(len(block), bool)
            assert score["total_rmse_deg"] == pytest.approx(
                _rotation_rmse_deg(results.quat, block.true_quat, where), rel=1e-6
            )
            # the reference position moved to start where the estimate starts; the error at the end
            reference_end = block.true_pos_m[-1] - block.true_pos_m[0] + results.pos_m[0]
            assert score["position_final_m"] == pytest.approx(
                np.linalg.norm(results.pos_m[-1] - reference_end), rel=1e-6
            )
            assert score["trajectory"]["end_to_start_m"] == pytest.approx(
                np.linalg.norm(results.pos_m[-1] - results.pos_m[0]), rel=1e-9
            )
            assert not score["offline"] and score["samples_per_cpu_s"] > 0
    walk = report["logs"][2]["scores"]
    assert all(
        s["total_rmse_deg"] is None and s["position_final_m"] is None for s in walk
    )  # JSON null, not NaN
    mean = report["mean"]["tuned"]
    totals = [r["scores"][0]["total_rmse_deg"] for r in report["logs"][:2]]
    assert (
        mean["total_rmse_deg"] == pytest.approx(np.mean(totals))
        and mean["total_rmse_deg_logs"] == 2
    )
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 3 * 2 and rows[0]["engine"] == "tuned" and rows[1]["engine"] == "seed"
    assert (
        rows[4]["total_rmse_deg"] == "" and float(rows[4]["path_m"]) > 1.0
    )  # no reference: trajectory only


def test_the_text_report_has_a_table_per_log_and_the_means(logs, capsys):
    assert (
        main(
            [
                "score",
                str(logs / "a-figure8.csv"),
                str(logs / "c-walk-no-reference.csv"),
                "--engines",
                "smooth",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "a-figure8.csv (20.0 s, 5,000 samples, reference attitude and position)" in text
    assert "c-walk-no-reference.csv (20.0 s, 5,000 samples, no reference: trajectory only)" in text
    smooth_rows = [line.split() for line in text.splitlines() if line.strip().startswith("smooth")]
    assert smooth_rows[0][1] == "offline"  # a smoother always runs offline
    assert smooth_rows[1][2:5] == ["–", "–", "–"]  # no reference attitude: no attitude figures
    assert "mean over the 2 logs" in text and smooth_rows[2][1] == "1"  # one log with a reference


def test_a_stretch_is_scored_as_the_window_scores_a_range(logs, capsys):
    assert (
        main(
            [
                "score",
                str(logs / "a-figure8.csv"),
                "--engines",
                "tuned",
                "--start-s",
                "5",
                "--stop-s",
                "12",
                "--json",
            ]
        )
        == 0
    )
    score = json.loads(capsys.readouterr().out)["logs"][0]
    block = open_log(logs / "a-figure8.csv").read_all().slice_time(5.0, 12.0)
    results = process_block(block, engine="tuned")
    assert score["samples"] == len(block) and score["duration_s"] == pytest.approx(block.duration_s)
    assert score["scores"][0]["total_rmse_deg"] == pytest.approx(
        _rotation_rmse_deg(results.quat, block.true_quat, block.moving), rel=1e-6
    )


def test_a_bad_log_is_named_and_the_others_still_scored(logs, tmp_path, capsys):
    broken = tmp_path / "broken.csv"
    broken.write_text("# imuscope log v1\ntime_s,acc_x_g\n0.0,abc\n")
    assert (
        main(
            [
                "score",
                str(logs / "b-rotate.csv"),
                str(broken),
                str(tmp_path / "missing.csv"),
                "--engines",
                "tuned",
            ]
        )
        == 2
    )
    captured = capsys.readouterr()
    assert "b-rotate.csv (20.0 s" in captured.out
    assert (
        f"imuscope score: {broken}" in captured.err
        and "missing.csv: no such file or folder" in captured.err
    )


def test_an_unknown_engine_or_nothing_to_score_is_refused(logs, tmp_path, capsys):
    assert main(["score", str(logs), "--engines", "tuned,kalman"]) == 2
    assert "unknown engine 'kalman'; valid:" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["score", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "no log in this folder" in err and "nothing to score" in err


def test_on_broad_it_agrees_with_the_benchmarks_own_scoring(capsys, monkeypatch):
    """The benchmark reads the trials with scipy.io.loadmat and scores them itself."""
    monkeypatch.syspath_prepend(str(REPO / "benchmarks"))
    from bench_orientation_broad import _score_trial, broad_dir

    trials = sorted(broad_dir().glob("*.mat"))[:4]
    if not trials:
        pytest.skip("BROAD trials not found in the shared data")
    assert main(["score", *map(str, trials), "--engines", "tuned,vqf-offline", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for trial, record in zip(trials, report["logs"]):
        _, bench = _score_trial((str(trial), ["tuned", "vqf-offline"]))
        for score in record["scores"]:
            figures = bench[score["engine"]]
            assert score["total_rmse_deg"] == pytest.approx(figures["total"], rel=1e-9)
            assert score["heading_rmse_deg"] == pytest.approx(figures["heading"], rel=1e-9)
            assert score["inclination_rmse_deg"] == pytest.approx(figures["inclination"], rel=1e-9)


def test_on_ground_zero_of_an_engine_levelled_on_the_accelerometer_is_explained(tmp_path, capsys):
    path = tmp_path / "walk.csv"
    with CsvV1Writer(path, {"device": "PhidgetSpatial 3/3/3 1056"}) as writer:
        writer.write(simulate("walk", duration_s=20, seed=1))
    assert main(["score", str(path), "--engines", "seed,seed-compass"]) == 0
    lines = capsys.readouterr().out.splitlines()
    row = next(line for line in lines if line.strip().startswith("seed-compass"))
    assert (
        row.split()[-2] == "0.000" and float(row.split()[-3]) > 1.0
    )  # on ground 0, end→start metres
    assert any(
        line.strip().startswith("seed-compass: on ground 0 by construction") for line in lines
    )
    assert not any(line.strip().startswith("seed:") for line in lines)
