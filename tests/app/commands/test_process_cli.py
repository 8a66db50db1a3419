"""``imuscope process`` on every shared format, ``imuscope engines``, ``imuscope bench``."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.logs import write_log
from imuscope.core.logs.results import RESULT_COLUMNS
from imuscope.core.simulator import simulate
from tests.support.data import need


def read_results(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=object)
    return header, body


def check_results(path, n_rows):
    header, body = read_results(path)
    assert tuple(header[: len(RESULT_COLUMNS)]) == RESULT_COLUMNS
    assert len(body) == n_rows
    fixed = body[:, : len(RESULT_COLUMNS)].astype(float)
    assert np.isfinite(fixed).all()
    np.testing.assert_allclose(np.linalg.norm(fixed[:, 1:5], axis=1), 1.0, atol=1e-6)
    assert set(np.unique(fixed[:, 14])) <= {0.0, 1.0}
    assert (np.diff(fixed[:, 0]) >= 0).all()
    return header, fixed


@pytest.fixture(scope="module")
def csv_v1_log(tmp_path_factory):
    block = simulate("walk", duration_s=8, seed=1, sample_interval_ms=4)
    path = tmp_path_factory.mktemp("logs") / "walk.csv"
    write_log(path, block, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4})
    return path, len(block)


def test_process_csv_v1(csv_v1_log, tmp_path, capsys):
    path, n = csv_v1_log
    out = tmp_path / "res.csv"
    assert main(["process", str(path), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (
        summary["rows"] == n and summary["engine"] == "ins" and summary["offline"]
    )  # the auto default, as the app replays a log
    header, _ = check_results(out, n)
    for extra in ("gyro_bias_x_dps", "mag_disturbed", "acc_rejected"):
        assert extra in header


def test_a_gz_output_is_the_same_results_compressed(csv_v1_log, tmp_path):
    import gzip

    path, _ = csv_v1_log
    plain, packed = (
        tmp_path / "out.csv",
        tmp_path / "compressed" / "out.csv.gz",
    )  # a folder made for it too
    assert main(["process", str(path), "--out", str(plain)]) == 0
    assert main(["process", str(path), "--out", str(packed)]) == 0
    assert gzip.decompress(packed.read_bytes()) == plain.read_bytes()
    assert packed.stat().st_size < plain.stat().st_size / 2


@pytest.mark.parametrize(
    "relative",
    [
        "xio-fusion/sensor_data.csv",
        "xio-gait/short_walk.csv",
        "vqf/imu_data.npz",
        "broad/16_undisturbed_fast_translation_B.mat",
    ],
)
def test_process_shared_formats(relative, tmp_path):
    path = need(relative)
    from imuscope.core.logs import read_log

    n = len(read_log(path))
    out = tmp_path / "res.csv"
    assert main(["process", str(path), "--out", str(out)]) == 0
    check_results(out, n)


@pytest.mark.parametrize(
    "options",
    [
        ["--engine", "seed"],
        ["--offline"],
        ["--no-zupt", "--engine", "fusion"],
        ["--engine", "vqf-offline", "--offline"],
    ],
)
def test_process_options(options, csv_v1_log, tmp_path):
    path, n = csv_v1_log
    out = tmp_path / "res.csv"
    assert main(["process", str(path), "--out", str(out), *options]) == 0
    _, fixed = check_results(out, n)
    if "--no-zupt" in options:
        assert fixed[:, 14].sum() == 0


def test_no_zupt_changes_the_position(csv_v1_log, tmp_path):
    path, _ = csv_v1_log
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["process", str(path), "--out", str(a), "--engine", "seed"]) == 0
    assert main(["process", str(path), "--out", str(b), "--engine", "seed", "--no-zupt"]) == 0
    pa, pb = (read_results(p)[1][:, :15].astype(float) for p in (a, b))
    assert np.linalg.norm(pa[-1, 11:14] - pb[-1, 11:14]) > 0.01


def test_calibration_in_the_log_header_is_applied(tmp_path):
    block = simulate("rest", duration_s=4, seed=2, sample_interval_ms=4)
    from dataclasses import replace

    biased = replace(block, gyro_dps=block.gyro_dps + np.array([0.0, 0.0, 2.0]))
    plain, calibrated = tmp_path / "plain.csv", tmp_path / "cal.csv"
    write_log(plain, biased, {"data_interval_ms": 4})
    write_log(
        calibrated,
        biased,
        {"data_interval_ms": 4, "calibration": {"gyro": {"offsets_dps": [0.0, 0.0, 2.0]}}},
    )
    outs = []
    for log in (plain, calibrated):
        out = tmp_path / (log.stem + "_res.csv")
        assert main(["process", str(log), "--out", str(out), "--engine", "seed"]) == 0
        outs.append(read_results(out)[1][:, 1:5].astype(float))
    from imuscope.core.frames import quat_angle_deg

    turned = [quat_angle_deg(q[-10], q[30]) for q in outs]
    assert turned[0] > 5.0  # 2 °/s for ~4 s
    assert turned[1] < 0.5


def test_corrections_the_driver_already_applied_are_not_applied_again(tmp_path):
    # the USB driver records {"host": …, "factory": …}: corrections already in the samples
    block = simulate("rest", duration_s=4, seed=2, sample_interval_ms=4)
    log = tmp_path / "usb.csv"
    write_log(
        log,
        block,
        {
            "data_interval_ms": 4,
            "calibration": {
                "host": {"gyro_offsets_dps": [0.0, 0.0, 2.0]},
                "factory": {"gyro_offsets_dps": [0.0, 0.0, 2.0]},
            },
        },
    )
    out = tmp_path / "res.csv"
    assert main(["process", str(log), "--out", str(out), "--engine", "seed"]) == 0
    from imuscope.core.frames import quat_angle_deg

    q = read_results(out)[1][:, 1:5].astype(float)
    assert quat_angle_deg(q[-10], q[30]) < 0.5


def test_bad_input_exits_2_with_a_clean_message(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("this is not a log\n1,2,3\n")
    assert main(["process", str(bad), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "Traceback" not in err
    assert main(["process", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o.csv")]) == 2
    assert "missing.csv" in capsys.readouterr().err


def test_unknown_engine_exits_2(csv_v1_log, tmp_path, capsys):
    assert (
        main(["process", str(csv_v1_log[0]), "--out", str(tmp_path / "o.csv"), "--engine", "nope"])
        == 2
    )
    assert "valid" in capsys.readouterr().err


def test_engines_lists_every_engine(capsys):
    from imuscope.core.fusion import ENGINES

    assert main(["engines"]) == 0
    text = capsys.readouterr().out
    for name in ENGINES:
        assert name in text
    assert main(["engines", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = {e["name"] for e in data["engines"]}
    assert names == set(ENGINES)
    assert any(e["default"] == "online" for e in data["engines"])


def test_bench_json_has_every_engine_and_the_peers(capsys):
    assert main(["bench", "--json", "--seconds", "4"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # progress goes to stderr, the JSON stays alone on stdout
    from imuscope.core.fusion import ENGINES

    progress = captured.err.splitlines()
    assert "making the 4 s log" in progress[0] and progress[-1].endswith("done")
    for number, name in enumerate(ENGINES, 1):
        assert any(line.endswith(f"engine {number} of {len(ENGINES)}: {name}") for line in progress)
    seconds = [float(line.split()[2]) for line in progress]
    assert seconds == sorted(seconds)  # each line with the time since the start

    assert {r["engine"] for r in data["engines"]} == set(ENGINES)
    assert all(r["engine_samples_per_s"] > 0 for r in data["engines"])
    assert {p["peer"] for p in data["peers"]} >= {
        "vqf.offlineVQF (bare)",
        "imufusion.Ahrs loop (bare)",
    }
    # each library-wrapping engine beside its library called bare on the same samples
    wrappers = {(w["engine"], w["library"]): w for w in data["wrappers"]}
    assert {engine for engine, _ in wrappers} == {"fusion", "vqf", "vqf-offline"}
    for w in wrappers.values():
        assert w["ratio"] == pytest.approx(w["library_samples_per_s"] / w["engine_samples_per_s"])


def test_results_csv_numbers_round_trip(tmp_path):
    from imuscope.core.logs.results_csv import write_results_csv
    from imuscope.core.logs.results import Results

    rng = np.random.default_rng(0)
    n = 1000
    values = rng.normal(0, 1, (n, 3)) * np.array([1e-7, 3.0, 12345.0])
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    bias = rng.normal(0, 0.1, (n, 3))
    bias[5] = np.nan
    res = Results(
        np.arange(n) * 0.004,
        quat,
        values,
        -values,
        values * 2,
        rng.random(n) > 0.5,
        {"gyro_bias_dps": bias, "mag_disturbed": rng.random(n) > 0.5},
    )
    path = tmp_path / "r.csv"
    write_results_csv(res, path)
    header, body = read_results(path)
    fixed = body[:, :15].astype(float)
    np.testing.assert_allclose(fixed[:, 0], res.time_s, atol=5e-7)
    np.testing.assert_allclose(fixed[:, 1:5], quat, atol=5e-9)
    np.testing.assert_allclose(fixed[:, 5:8], values, atol=5e-7)
    np.testing.assert_allclose(fixed[:, 11:14], values * 2, atol=5e-7)
    assert (fixed[:, 14] == res.stationary).all()
    col = header.index("gyro_bias_x_dps")
    assert body[5, col] == ""  # NaN → empty cell, as in the log format
    np.testing.assert_allclose(body[6:, col].astype(float), bias[6:, 0], atol=5e-6)
    assert not any(cell.startswith("-0.000000") and float(cell) == 0 for cell in body[:, 5])


def test_x_io_walk_closes_its_loop_better_than_x_ios_own_tracker(tmp_path, capsys):
    """The benchmark's claim as a regression test: x-io's tracker ends 82 mm from the start."""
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
    summary = json.loads(capsys.readouterr().out)
    loop_error_m = float(np.linalg.norm(summary["final_position_m"]))
    assert loop_error_m < 0.082, f"loop closes to {loop_error_m * 1000:.0f} mm"
    # without zero-velocity updates the same walk drifts off by metres
    assert (
        main(["process", str(walk), "--out", str(out), "--engine", "fusion", "--no-zupt", "--json"])
        == 0
    )
    assert np.linalg.norm(json.loads(capsys.readouterr().out)["final_position_m"]) > 5.0


def test_profile_option_applies_a_calibration_file_and_refuses_a_bad_one(
    csv_v1_log, tmp_path, capsys
):
    csv_v1_log = csv_v1_log[0]
    out = tmp_path / "res.csv"
    cal = tmp_path / "gyro.json"
    cal.write_text(json.dumps({"accepted": True, "offsets_dps": [0.0, 0.0, 3.0]}))
    assert (
        main(
            [
                "process",
                str(csv_v1_log),
                "--out",
                str(out),
                "--engine",
                "seed",
                "--profile",
                str(cal),
            ]
        )
        == 0
    )
    plain = tmp_path / "plain.csv"
    assert main(["process", str(csv_v1_log), "--out", str(plain), "--engine", "seed"]) == 0
    with_cal, without = (
        read_results(out)[1][:, 1:5].astype(float),
        read_results(plain)[1][:, 1:5].astype(float),
    )
    from imuscope.core.frames import quat_angle_deg

    assert (
        np.max(quat_angle_deg(with_cal, without)) > 1.0
    )  # 3 °/s removed makes a visible difference
    broken = tmp_path / "broken.json"
    broken.write_text('{"offsets_dps": [0, 0, NaN]}')
    capsys.readouterr()
    assert main(["process", str(csv_v1_log), "--out", str(out), "--profile", str(broken)]) == 2
    assert "broken.json" in capsys.readouterr().err


def test_a_stretch_of_a_log_is_processed_on_its_own(csv_v1_log, tmp_path, capsys):
    path, _ = csv_v1_log
    part, piece = tmp_path / "part.csv", tmp_path / "piece.csv"
    assert main(["process", str(path), "--out", str(part), "--start-s", "2", "--stop-s", "5"]) == 0
    _, fixed = check_results(part, 750)  # 2.000 ≤ t < 5.000 s at 4 ms
    assert fixed[0, 0] == pytest.approx(2.0) and fixed[-1, 0] == pytest.approx(4.996)
    # the same as processing that stretch cut out as a log of its own: it starts afresh there
    cut = tmp_path / "cut.csv"
    write_log(
        cut,
        simulate("walk", duration_s=8, seed=1).slice_time(2.0, 5.0),
        {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4},
    )
    assert main(["process", str(cut), "--out", str(piece)]) == 0
    assert part.read_bytes() == piece.read_bytes()
    capsys.readouterr()
    assert main(["process", str(path), "--out", str(tmp_path / "none.csv"), "--start-s", "20"]) == 2
    assert "walk.csv: no samples from 20.0 s" in capsys.readouterr().err


def test_a_folder_of_logs_is_processed_log_by_log_into_a_folder(tmp_path, capsys):
    from tests.support.recordings import simulated_log

    logs = tmp_path / "trials"
    (logs / "day2").mkdir(parents=True)
    simulated_log(logs / "a.csv", "figure8", 6.0, seed=1)
    simulated_log(logs / "day2" / "b.csv", "rotate", 6.0, seed=2)
    (logs / "README.md").write_text("# notes\n")
    out = logs / "results"  # inside the folder: a second run must not take the results for logs
    assert main(["process", str(logs), "--out", str(out), "--json"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [json.loads(line)["input"] for line in lines] == [
        str(logs / "a.csv"),
        str(logs / "day2" / "b.csv"),
    ]
    for log, written in (
        (logs / "a.csv", out / "a-results.csv"),
        (logs / "day2" / "b.csv", out / "day2" / "b-results.csv"),
    ):
        single = tmp_path / "single.csv"
        assert main(["process", str(log), "--out", str(single)]) == 0
        assert written.read_bytes() == single.read_bytes()  # what processing the log alone writes
    assert main(["process", str(logs), "--out", str(out)]) == 0
    assert "2 of 2 logs processed" in capsys.readouterr().err


def test_a_folder_run_names_a_bad_log_and_refuses_a_file_as_its_output(tmp_path, capsys):
    from tests.support.recordings import simulated_log

    logs = tmp_path / "trials"
    logs.mkdir()
    simulated_log(logs / "good.csv", "rest", 3.0, seed=1)
    (logs / "bad.csv").write_text(
        "# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n0.0,0,0,abc\n"
    )
    assert main(["process", str(logs), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"imuscope process: {logs / 'bad.csv'}" in err and "1 of 2 logs processed" in err
    assert (tmp_path / "out" / "good-results.csv").is_file()
    (tmp_path / "a-file").write_text("")
    assert main(["process", str(logs), "--out", str(tmp_path / "a-file")]) == 2
    assert "for a folder of logs, --out names a folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["process", str(tmp_path / "empty"), "--out", str(tmp_path / "o")]) == 2
    assert "no log in this folder" in capsys.readouterr().err


def test_the_json_summary_of_a_log_that_did_not_move_is_strict_json(tmp_path, capsys):
    from imuscope.core.files.jsonio import loads_strict

    log = tmp_path / "one-sample.csv"  # a path of 0 m: no share of it to give
    write_log(
        log, simulate("rest", duration_s=1.0, seed=1).take(slice(0, 1)), {"data_interval_ms": 4}
    )
    assert main(["process", str(log), "--out", str(tmp_path / "r.csv"), "--json"]) == 0
    summary = loads_strict(capsys.readouterr().out)  # NaN would be refused here
    assert summary["trajectory"]["path_m"] == 0.0 and summary["trajectory"]["closure_share"] is None


def test_a_log_is_processed_offline_by_default_as_the_app_does_and_causal_on_request(
    csv_v1_log, tmp_path, capsys
):
    path, _ = csv_v1_log
    runs = {}
    for name, options in (("default", []), ("offline", ["--offline"]), ("causal", ["--causal"])):
        out = tmp_path / f"{name}.csv"
        assert main(["process", str(path), "--out", str(out), "--json", *options]) == 0
        runs[name] = (
            json.loads(capsys.readouterr().out),
            read_results(out)[1][:, :15].astype(float),
        )
    assert (
        runs["default"][0]["offline"] is True and runs["default"][0]["engine"] == "ins"
    )  # the auto default
    assert runs["default"][0]["mounting"]["kind"] and runs["default"][0]["mounting"]["description"]
    assert runs["causal"][0]["offline"] is False and runs["causal"][0]["engine"] == "tuned"
    np.testing.assert_array_equal(runs["default"][1], runs["offline"][1])  # --offline: the same run
    assert np.abs(runs["default"][1] - runs["causal"][1]).max() > 1e-6
    assert main(["process", str(path), "--out", str(tmp_path / "x.csv")]) == 0
    assert "(offline)" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:  # one or the other
        main(["process", str(path), "--out", str(tmp_path / "y.csv"), "--offline", "--causal"])
    assert stop.value.code == 2


def test_an_engine_levelled_on_each_accelerometer_sample_gets_a_warning_not_a_silent_zero(
    tmp_path, capsys
):
    """seed-compass's "on ground 0.000 m" beside metres end to start: its tilt comes from each
    sample's own specific force, which therefore always points straight up in the world frame; the
    linear acceleration is vertical by construction. The summary says so."""
    log = tmp_path / "walk.csv"
    write_log(log, simulate("walk", duration_s=20, seed=1), {"data_interval_ms": 4})
    runs = {}
    for engine in ("seed-compass", "seed"):
        assert (
            main(
                [
                    "process",
                    str(log),
                    "--out",
                    str(tmp_path / f"{engine}.csv"),
                    "--engine",
                    engine,
                    "--causal",
                    "--json",
                ]
            )
            == 0
        )
        captured = capsys.readouterr()
        runs[engine] = (json.loads(captured.out), captured.err)
    summary, err = runs["seed-compass"]
    assert (
        summary["trajectory"]["end_to_start_horizontal_m"]
        < 1e-6
        < 1.0
        < summary["trajectory"]["end_to_start_m"]
    )
    assert (
        any("no horizontal part" in w for w in summary["warnings"])
        and "warning: the engine's attitude" in err
    )
    assert (
        runs["seed"][0]["warnings"] == []
        and runs["seed"][0]["trajectory"]["end_to_start_horizontal_m"] > 0.01
    )


def test_process_with_the_ins_says_what_it_took_the_walk_for_and_gives_no_foot_hint(
    tmp_path, capsys
):
    walk = need("xio-gait/short_walk.csv")
    assert (
        main(["process", str(walk), "--out", str(tmp_path / "r.csv"), "--engine", "ins", "--json"])
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["engine"] == "ins" and summary["mounting"]["kind"] == "foot-mounted walk"
    assert (
        summary["zupt_preset"].startswith("shoe:") and summary["hint"] is None
    )  # it chose its detector itself
    assert summary["trajectory"]["end_to_start_horizontal_m"] < 0.1  # the walk returns to its start


def test_a_walk_with_no_flags_runs_the_ins_the_auto_default_as_with_engine_ins(tmp_path, capsys):
    walk = need("xio-gait/short_walk.csv")
    assert main(["process", str(walk), "--out", str(tmp_path / "default.csv"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (
        summary["engine"] == "ins"
        and summary["mounting"]["kind"] == "foot-mounted walk"
        and summary["hint"] is None
    )
    assert "shoe threshold" in summary["mounting"]["description"].lower()
    assert main(["process", str(walk), "--out", str(tmp_path / "ins.csv"), "--engine", "ins"]) == 0
    assert "detector: a foot-mounted walk" in capsys.readouterr().err  # said in the text output too
    assert (tmp_path / "default.csv").read_bytes() == (tmp_path / "ins.csv").read_bytes()


def test_an_explicit_threshold_preset_wins_over_auto_and_a_walk_is_then_pointed_to_the_default(
    tmp_path, capsys
):
    walk = need("xio-gait/short_walk.csv")
    assert (
        main(
            [
                "process",
                str(walk),
                "--out",
                str(tmp_path / "hand.csv"),
                "--zupt-preset",
                "hand",
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert (
        summary["engine"] == "smooth" and "mounting" not in summary
    )  # as before auto was the default
    assert "try the default" in summary["hint"]
    assert (
        main(
            [
                "process",
                str(walk),
                "--out",
                str(tmp_path / "shoe.csv"),
                "--zupt-preset",
                "shoe",
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)  # a literature detector lives in the INS only
    assert (
        summary["engine"] == "ins"
        and summary["mounting"]["kind"] == "as asked"
        and summary["zupt_preset"] == "shoe"
    )


def test_a_log_whose_runs_the_auto_default_treats_differently_keeps_its_columns(tmp_path, capsys):
    """A walk, a silence of 5 s, then 1.5 s of a figure-8: the INS runs on the first run and
    hands the second (too short to classify) to the attitude engine; the results file has one header, and the
    position's σ is empty (unknown) on the second run's rows."""
    from dataclasses import replace

    from imuscope.core.samples import SampleBlock

    walk = simulate("walk", duration_s=12.0, seed=2)
    figure8 = simulate("figure8", duration_s=1.5, seed=3)  # too short for the INS
    later = replace(figure8, time_s=figure8.time_s + walk.time_s[-1] + 5.0)
    log, out = tmp_path / "two-runs.csv", tmp_path / "r.csv"
    write_log(log, SampleBlock.concat([walk, later]), {"data_interval_ms": 4})
    assert main(["process", str(log), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    header, body = read_results(out)
    assert len(body) == len(walk) + len(figure8) and header.count("time_s") == 1
    sd = body[:, header.index("pos_sd_e_m")]
    assert all(sd[: len(walk)] != "") and all(sd[len(walk) :] == "")  # the INS's σ, then unknown
    assert any("silence" in w for w in summary["warnings"])
