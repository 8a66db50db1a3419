"""Engine parameters on the command line: ``imuscope engines NAME`` lists them, ``--engine
NAME:PARAM=VALUE`` runs with them (process, score, report, stream) and ``score --sweep`` scores
every value; a wrong one is refused before anything is written or opened."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.fusion import ENGINES, get_engine
from imuscope.core.logs import CsvV1Writer, open_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.logs.results_csv import write_results_csv
from imuscope.core.analysis.scoring import score_engine
from imuscope.core.simulator import simulate


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "figure8.csv"
    with CsvV1Writer(
        path, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}
    ) as writer:
        writer.write(simulate("figure8", duration_s=12.0, seed=1))
    return path


def test_engines_name_lists_every_parameter_with_its_default_and_range(capsys):
    assert main(["engines", "vqf"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("vqf: VQF 9D online")
    rows = {line.split()[0]: line for line in lines[2:-1]}
    assert list(rows) == [p.name for p in ENGINES["vqf"].parameters]
    assert (
        "9 s" in rows["tauMag"]
        and "0.01 … 1000 s" in rows["tauMag"]
        and "compass" in rows["tauMag"]
    )
    assert "true" in rows["restBiasEstEnabled"] and "on/off" in rows["restBiasEstEnabled"]
    assert lines[-1] == "set them as --engine vqf:tauAcc=3[,NAME=VALUE…]"
    assert main(["engines", "default", "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert (
        row["name"] == "tuned"
        and {
            "name": "tauMag",
            "default": 20.0,
            "unit": "s",
            "minimum": 0.01,
            "maximum": 1000.0,
        }.items()
        <= row["parameters"][1].items()
    )
    assert main(["engines", "kalman"]) == 2
    assert "unknown engine 'kalman'; valid:" in capsys.readouterr().err


def test_the_plain_list_is_unchanged_one_engine_a_line(capsys):
    assert main(["engines"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names == list(ENGINES)


def test_process_runs_the_engine_with_the_parameters_given(log, tmp_path, capsys):
    out = tmp_path / "tuned.csv"
    assert (
        main(
            [
                "process",
                str(log),
                "--out",
                str(out),
                "--engine",
                "vqf:tauMag=2,tauAcc=1.5",
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert (
        summary["engine"] == "vqf:tauAcc=1.5,tauMag=2"
    )  # canonical: in the order the engine declares them
    assert (
        summary["engine_parameters"]["tauMag"] == 2.0
        and summary["engine_parameters"]["restThGyr"] == 2.0
    )
    expected = tmp_path / "expected.csv"
    block = open_log(log).read_all()
    write_results_csv(
        process_block(block, engine=get_engine("vqf", tauMag=2.0, tauAcc=1.5), offline=True),
        expected,
    )
    assert out.read_bytes() == expected.read_bytes()
    plain = tmp_path / "plain.csv"
    assert main(["process", str(log), "--out", str(plain), "--engine", "vqf"]) == 0
    assert plain.read_bytes() != out.read_bytes()
    assert "engine vqf (offline)," in capsys.readouterr().err


@pytest.mark.parametrize("command", ["process", "report"])
def test_a_wrong_parameter_is_refused_and_nothing_is_written(log, tmp_path, capsys, command):
    out = tmp_path / "out.file"
    assert main([command, str(log), "--out", str(out), "--engine", "vqf:tauMagic=3"]) == 2
    err = capsys.readouterr().err
    assert (
        f"imuscope {command}: engine 'vqf' has no parameter 'tauMagic'; its parameters: tauAcc, tauMag"
        in err
    )
    assert not out.exists()


def test_report_names_the_engine_with_its_parameters(log, tmp_path):
    out = tmp_path / "page.html"
    assert (
        main(["report", str(log), "--out", str(out), "--engine", "smooth:tauMag=10", "--no-scores"])
        == 0
    )
    assert "engine smooth:tauMag=10, offline" in out.read_text(encoding="utf-8")


def test_a_sweep_scores_each_value_as_scoring_it_alone_does(log, capsys):
    assert (
        main(
            [
                "score",
                str(log),
                "--engines",
                "tuned,fusion:gain=0.2",
                "--sweep",
                "tauMag=5,40",
                "--json",
            ]
        )
        == 2
    )
    assert (
        "engine 'fusion' has no parameter 'tauMag'" in capsys.readouterr().err
    )  # the sweep must fit every engine
    assert (
        main(["score", str(log), "--engines", "tuned", "--sweep", "tauMag=2,5,20", "--json"]) == 0
    )
    scores = json.loads(capsys.readouterr().out)["logs"][0]["scores"]
    assert [s["engine"] for s in scores] == ["tuned:tauMag=2", "tuned:tauMag=5", "tuned"]
    block = open_log(log).read_all()
    for score in scores:
        expected = score_engine(block, score["engine"])
        assert score["total_rmse_deg"] == pytest.approx(expected.total_rmse_deg, rel=1e-12)
    totals = [s["total_rmse_deg"] for s in scores]
    # each value gave its own attitude (within its first tauMag seconds VQF converges alike: a 12 s log)
    assert len(set(np.round(totals, 9))) == 3


def test_score_text_table_widens_for_long_specs(log, capsys):
    assert main(["score", str(log), "--engines", "vqf:tauAcc=2,tauMag=30,restThGyr=1.5,seed"]) == 0
    lines = capsys.readouterr().out.splitlines()
    header, vqf, seed = lines[1], lines[2], lines[3]
    assert vqf.split()[:2] == ["vqf:tauAcc=2,tauMag=30,restThGyr=1.5", "online"]
    assert seed.split()[0] == "seed"
    assert header.index("mode") == vqf.index("online") == seed.index("online")
    totals = {row.split()[0]: float(row.split()[2]) for row in (vqf, seed)}
    best = min(totals, key=totals.get)
    assert lines[-2] == f"lowest total RMSE: {best} ({totals[best]:.2f}°)"
    assert lines[-1].startswith("lowest final position error: ")


def test_stream_refuses_a_wrong_engine_before_opening_the_device(capsys, monkeypatch):
    import imuscope.app.commands.stream as stream

    monkeypatch.setattr(stream, "open_device", lambda url: pytest.fail("the device was opened"))
    assert main(["stream", "127.0.0.1:9", "--engine", "fusion:gain=-1", "--seconds", "1"]) == 2
    assert (
        "imuscope stream: engine 'fusion': gain = -1 is outside its range 0 … 10"
        in capsys.readouterr().err
    )


def test_process_takes_detector_thresholds_and_reports_them(log, tmp_path, capsys):
    from imuscope.core.motion.zupt import with_zupt_preset

    out = tmp_path / "loose.csv"
    assert (
        main(
            [
                "process",
                str(log),
                "--out",
                str(out),
                "--engine",
                "tuned",
                "--zupt-preset",
                "hand:gyro_threshold_dps=60,acc_tolerance_g=0.2",
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["zupt_thresholds"] == {
        "window_s": 0.1,
        "acc_tolerance_g": 0.2,
        "gyro_threshold_dps": 60.0,
    }
    expected = tmp_path / "expected.csv"
    block = open_log(log).read_all()
    write_results_csv(
        process_block(
            block,
            engine="tuned",
            offline=True,
            profile=with_zupt_preset(
                {"zupt": {"preset": "hand"}}, "hand:gyro_threshold_dps=60,acc_tolerance_g=0.2"
            ),
        ),
        expected,
    )
    assert out.read_bytes() == expected.read_bytes()
    with pytest.raises(SystemExit) as raised:
        main(
            [
                "process",
                str(log),
                "--out",
                str(tmp_path / "bad.csv"),
                "--zupt-preset",
                "foot:gyro=3",
            ]
        )
    assert raised.value.code == 2
    assert "the foot detector has no parameter 'gyro'" in capsys.readouterr().err
    assert not (tmp_path / "bad.csv").exists()


def test_a_detector_sweep_scores_each_threshold_with_every_engine(log, tmp_path, capsys):
    from imuscope.app.commands.process import header_profile
    from imuscope.core.motion.zupt import with_zupt_preset

    out = tmp_path / "scores.csv"
    assert (
        main(
            [
                "score",
                str(log),
                "--engines",
                "tuned",
                "--sweep",
                "tauMag=5,20",
                "--sweep",
                "gyro_threshold_dps=4,16",
                "--json",
                "--csv",
                str(out),
            ]
        )
        == 0
    )
    scores = json.loads(capsys.readouterr().out)["logs"][0]["scores"]
    assert [(s["engine"], s["detector"]) for s in scores] == [
        ("tuned:tauMag=5", "hand:gyro_threshold_dps=4"),
        ("tuned", "hand:gyro_threshold_dps=4"),
        ("tuned:tauMag=5", "hand:gyro_threshold_dps=16"),
        ("tuned", "hand:gyro_threshold_dps=16"),
    ]
    block = open_log(log).read_all()
    profile = header_profile(open_log(log))
    for score in scores:
        expected = score_engine(
            block, score["engine"], with_zupt_preset(profile, score["detector"])
        )
        assert score["position_final_m"] == pytest.approx(expected.position_final_m, rel=1e-12)
    assert (
        scores[1]["position_final_m"] != scores[3]["position_final_m"]
    )  # the detector changed the path
    assert scores[1]["total_rmse_deg"] == scores[3]["total_rmse_deg"]  # and not the attitude
    rows = list(__import__("csv").DictReader(out.open()))
    assert [row["detector"] for row in rows] == [s["detector"] for s in scores]


def test_a_detector_sweep_in_text_names_the_lowest_position_error(log, capsys):
    assert (
        main(
            [
                "score",
                str(log),
                "--engines",
                "smooth",
                "--zupt-preset",
                "foot",
                "--sweep",
                "gyro_threshold_dps=20,60",
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    rows = {line.split()[0] + " " + line.split()[1]: float(line.split()[7]) for line in lines[2:4]}
    assert list(rows) == ["smooth [foot:gyro_threshold_dps=20]", "smooth [foot]"]
    best = min(rows, key=rows.get)
    assert lines[-1] == f"lowest final position error: {best} ({rows[best]:.3f} m)"
    assert not any(
        line.startswith("lowest total RMSE") for line in lines
    )  # the detector leaves it alone


@pytest.fixture
def setup_file(tmp_path):
    from imuscope.app.settings import Settings
    from imuscope.app.setup_file import write_setup

    settings = Settings(
        engine="vqf",
        engine_params={"vqf": {"tauMag": 2.0}},
        zupt_preset="foot",
        zupt_params={"foot": {"gyro_threshold_dps": 40.0}},
    )
    return write_setup(settings, tmp_path / "study.json")


def test_a_setup_from_the_app_runs_the_same_engine_and_detector_headless(
    log, setup_file, tmp_path, capsys
):
    assert (
        main(
            [
                "process",
                str(log),
                "--out",
                str(tmp_path / "a.csv"),
                "--setup",
                str(setup_file),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["engine"] == "vqf:tauMag=2"
    assert summary["zupt_thresholds"] == {
        "window_s": 0.05,
        "acc_tolerance_g": 0.1,
        "gyro_threshold_dps": 40.0,
    }
    # what the command line says comes first; the setup fills in the rest
    assert (
        main(
            [
                "process",
                str(log),
                "--out",
                str(tmp_path / "b.csv"),
                "--setup",
                str(setup_file),
                "--json",
                "--engine",
                "vqf:tauAcc=1",
                "--zupt-preset",
                "hand",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert (
        summary["engine"] == "vqf:tauAcc=1,tauMag=2"
        and summary["zupt_thresholds"]["gyro_threshold_dps"] == 8.0
    )
    assert (
        main(["score", str(log), "--engines", "tuned,vqf", "--setup", str(setup_file), "--json"])
        == 0
    )
    scores = json.loads(capsys.readouterr().out)["logs"][0]["scores"]
    assert [s["engine"] for s in scores] == ["tuned", "vqf:tauMag=2"]


def test_a_bad_setup_is_named_and_nothing_runs(log, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"engine": "vqf"}')
    assert main(["process", str(log), "--out", str(tmp_path / "c.csv"), "--setup", str(bad)]) == 2
    assert f"imuscope process: {bad}: not an imuscope setup" in capsys.readouterr().err
    assert not (tmp_path / "c.csv").exists()


def test_the_report_lists_the_engines_parameters_with_the_set_ones_marked(log, tmp_path):
    out = tmp_path / "page.html"
    assert (
        main(["report", str(log), "--out", str(out), "--engine", "smooth:tauMag=10", "--no-scores"])
        == 0
    )
    page = out.read_text(encoding="utf-8")
    assert "<h2>Parameters of smooth</h2>" in page
    assert '>tauMag</th><td class="n best">10</td><td class="n">20</td><td>s</td>' in page
    assert '>tauAcc</th><td class="n">3</td><td class="n">3</td>' in page
