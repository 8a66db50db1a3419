"""`imuscope calibrate compass|gyro|latency` end to end on CSV v1 logs written from the simulator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.logs import write_log
from imuscope.core.simulator import ErrorModel, simulate
from tests.support.recordings import tumble_then_rotate


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    errors = ErrorModel(hard_iron_gauss=(0.12, -0.05, 0.2), compass_delay_ms=12.0)
    out = {}
    for name, scenario, seconds in (("rest", "rest", 10.0), ("rotate", "rotate", 20.0)):
        path = folder / f"{name}.csv"
        write_log(path, simulate(scenario, seconds, seed=2, errors=errors), {"serial": "301234"})
        out[name] = path
    out["tumble"] = folder / "tumble.csv"
    write_log(out["tumble"], tumble_then_rotate(2, errors), {"serial": "301234"})
    return out


def run_json(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


def test_compass_accepts_a_tumble_and_writes_the_calibration(logs, tmp_path, capsys):
    out = tmp_path / "calibrations" / "cal.json"  # its folder is made
    code, result, _ = run_json(
        capsys, ["calibrate", "compass", str(logs["tumble"]), "--out", str(out), "--json"]
    )
    assert code == 0 and result["accepted"], result["reason"]
    for key in ("offset_gauss", "matrix", "field_gauss", "metrics", "phidget13"):
        assert key in result
    assert set(result["metrics"]) >= {"gaps_pct", "variance_pct", "wobble_pct", "fit_error_pct"}
    assert np.linalg.norm(np.array(result["offset_gauss"]) - [0.12, -0.05, 0.2]) < 0.005
    saved = json.loads(out.read_text())
    assert (
        saved["offset_gauss"] == result["offset_gauss"]
        and saved["provenance"]["serial"] == "301234"
    )


def test_compass_refuses_a_still_capture_with_exit_3(logs, tmp_path, capsys):
    out = tmp_path / "cal.json"
    code, result, _ = run_json(
        capsys, ["calibrate", "compass", str(logs["rest"]), "--out", str(out), "--json"]
    )
    assert code == 3 and not result["accepted"] and result["reason"]
    assert not out.exists()


def test_gyro_and_latency(logs, capsys):
    code, result, _ = run_json(capsys, ["calibrate", "gyro", str(logs["rest"]), "--json"])
    assert code == 0 and len(result["offsets_dps"]) == 3 and len(result["noise_dps"]) == 3
    assert "drift_dps_per_s" in result and result["drift_dps_per_s"] is None
    code, result, _ = run_json(capsys, ["calibrate", "gyro", str(logs["rotate"]), "--json"])
    assert code == 3 and not result["accepted"] and "not still" in result["reason"]
    code, result, _ = run_json(capsys, ["calibrate", "latency", str(logs["rotate"]), "--json"])
    assert (
        code == 0
        and abs(result["latency_samples"] - 3) <= 1
        and len(result["residual_by_lag"]) == 41
    )


def test_human_readable_output_and_bad_input(logs, tmp_path, capsys):
    assert main(["calibrate", "compass", str(logs["tumble"])]) == 0
    text = capsys.readouterr().out
    assert "ACCEPTED" in text and "gaps" in text and "Phidget 13" in text
    bad = tmp_path / "bad.csv"
    bad.write_text("# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n0.0,1,2,x\n")
    assert main(["calibrate", "gyro", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err and "Traceback" not in err


def test_save_profile_stores_an_accepted_calibration_and_refuses_without_serial(
    logs, tmp_path, capsys
):
    from imuscope.core.calibration.profiles import load_profile

    assert main(["calibrate", "gyro", str(logs["rest"]), "--save-profile", "301234"]) == 0
    saved = load_profile("301234")
    assert saved["gyro_offsets_dps"] is not None and len(saved["gyro_offsets_dps"]) == 3
    capsys.readouterr()
    # refused calibrations never reach the profile
    assert main(["calibrate", "compass", str(logs["rest"]), "--save-profile", "301234"]) == 3
    assert load_profile("301234")["compass"] is None
    capsys.readouterr()
    # a log without a serial needs one on the command line
    bare = tmp_path / "bare.csv"
    write_log(bare, simulate("rest", duration_s=10, seed=2), {})
    assert main(["calibrate", "gyro", str(bare), "--save-profile"]) == 2
    assert "--save-profile SERIAL" in capsys.readouterr().err


def test_an_output_that_cannot_be_written_is_a_clean_error(logs, tmp_path, capsys):
    in_the_way = tmp_path / "a-file"
    in_the_way.write_text("x")
    code = main(
        ["calibrate", "compass", str(logs["tumble"]), "--out", str(in_the_way / "cal.json")]
    )
    err = capsys.readouterr().err
    assert code == 2 and str(in_the_way / "cal.json") in err and "cannot write" in err


def test_a_calibration_captured_from_a_device_goes_into_its_profile_in_one_command(
    tmp_path, capsys
):
    from imuscope.core.logs import open_log
    from imuscope.core.calibration.profiles import load_profile

    kept = tmp_path / "still.csv"
    code, result, err = run_json(
        capsys,
        [
            "calibrate",
            "gyro",
            "--device",
            "sim",
            "--seconds",
            "8",
            "--keep-log",
            str(kept),
            "--save-profile",
            "--json",
        ],
    )
    assert code == 0 and result["accepted"] and result["duration_s"] == pytest.approx(8.0, abs=0.01)
    block = open_log(kept).read_all()
    assert len(block) == 2000  # the capture is kept, 8 s at 4 ms
    bias = open_log(kept).header["calibration"]["simulator"]["errors"]["gyro_bias_dps"]
    assert (
        np.abs(np.array(result["offsets_dps"]) - bias).max() < 0.01
    )  # the simulator's own bias, found
    assert (
        load_profile("SIM-1056")["gyro_offsets_dps"] == result["offsets_dps"]
    )  # in the profile of its serial
    # the compass: the simulator tumbles by itself; a capture not kept leaves nothing behind
    code, result, _ = run_json(capsys, ["calibrate", "compass", "--device", "sim", "--json"])
    assert code == 0 and result["accepted"] and "not kept" in result["provenance"]["source_file"]


def test_a_log_or_a_device_is_needed_not_both(logs, capsys):
    assert main(["calibrate", "gyro"]) == 2
    assert main(["calibrate", "gyro", str(logs["rest"]), "--device", "sim"]) == 2
    assert "give a log to calibrate from, or --device" in capsys.readouterr().err


def test_a_still_board_is_refused_with_each_reason_once_and_no_meaningless_figures(logs, capsys):
    assert main(["calibrate", "compass", str(logs["rest"])]) == 3
    text = capsys.readouterr().out
    reasons = [line for line in text.splitlines() if line.strip().startswith("reason:")]
    assert len(reasons) == len(set(reasons)) >= 2
    assert any("barely rotated" in r for r in reasons) and any("fitted field" in r for r in reasons)
    assert "1 of 100 regions" in text  # a still board faces one region, whatever the fit did
    for figure in ("dip angle", "variance", "offset:", "matrix", "Phidget 13", "nan"):
        assert figure not in text, figure
    assert "nothing saved (refused)" in text
    code, result, _ = run_json(capsys, ["calibrate", "compass", str(logs["rest"]), "--json"])
    assert (
        code == 3
        and result["model"] is None
        and result["offset_gauss"] is None
        and result["dip"] == {}
    )
    assert result["metrics"]["gaps_pct"] >= 98 and result["metrics"]["variance_pct"] is None


def test_a_partial_turn_gives_a_hard_iron_calibration_and_says_so(tmp_path, capsys):
    from imuscope.core.calibration.compass_formats import calibration_model, load_calibration

    hard = (0.12, -0.05, 0.2)
    log = tmp_path / "half-tumble.csv"
    write_log(
        log,
        simulate("calibration-tumble", 30.0, seed=2, errors=ErrorModel(hard_iron_gauss=hard)),
        {"serial": "301234"},
    )
    out = tmp_path / "cal.json"
    assert main(["calibrate", "compass", str(log), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "model:          hard-iron (offset only; soft iron: identity)" in text
    assert (
        "note: soft iron not fitted" in text
        and f"saved to {out}" in text
        and "µT (1 σ from the readings" in text
    )
    saved = json.loads(out.read_text())
    assert saved["model"] == "hard-iron" and calibration_model(saved) == "hard-iron"
    assert np.allclose(np.array(saved["matrix"]) / saved["matrix"][0][0], np.eye(3))
    assert (
        np.linalg.norm(np.array(saved["offset_gauss"]) - hard) * 100 < 3.5
    )  # µT: the measured bound
    assert 0 < np.linalg.norm(saved["offset_sigma_gauss"]) * 100 < 3
    load_calibration(out)  # a hard-iron file loads as any calibration


def test_a_hard_iron_calibration_keeps_the_profiles_soft_iron(tmp_path, capsys):
    from imuscope.core.calibration.profiles import load_profile, save_profile

    soft = np.array([[1.06, 0.03, 0.0], [0.03, 0.96, 0.02], [0.0, 0.02, 1.01]])
    errors = ErrorModel(hard_iron_gauss=(0.05, 0.02, -0.1), soft_iron=tuple(map(tuple, soft)))
    profile = load_profile("777")
    inverse = np.linalg.inv(soft)
    profile.set_compass(
        {"offset_gauss": [0.0, 0.0, 0.0], "matrix": inverse.tolist(), "field_gauss": 0.49}
    )
    save_profile(profile)
    log = tmp_path / "half.csv"
    write_log(log, simulate("calibration-tumble", 30.0, seed=5, errors=errors), {"serial": "777"})
    code, result, _ = run_json(capsys, ["calibrate", "compass", str(log), "--json"])
    assert (
        code == 0 and result["model"] == "hard-iron" and result["soft_iron_source"] == "profile 777"
    )
    shape = np.array(result["matrix"])
    np.testing.assert_allclose(
        shape / np.cbrt(np.linalg.det(shape)), inverse / np.cbrt(np.linalg.det(inverse)), atol=1e-9
    )
    # with the soft iron known, the offset alone comes out well
    assert np.linalg.norm(np.array(result["offset_gauss"]) - errors.hard_iron_gauss) * 100 < 1.0


def test_old_calibration_files_without_a_model_read_as_full(tmp_path):
    from imuscope.core.calibration.compass_formats import calibration_model, load_calibration
    from imuscope.core.errors import LogFormatError

    old = {"offset_gauss": [0.1, 0, 0], "matrix": np.eye(3).tolist(), "field_gauss": 0.5}
    assert calibration_model(old) == "full"
    path = tmp_path / "future.json"
    path.write_text(json.dumps({**old, "model": "magic"}))
    with pytest.raises(LogFormatError, match="model 'magic'"):
        load_calibration(path)


def test_a_device_capture_is_kept_only_when_asked_and_the_result_says_where_it_went(
    tmp_path, capsys
):
    import re

    assert main(["calibrate", "gyro", "--device", "sim", "--seconds", "4"]) == 0
    captured = capsys.readouterr()
    assert "capture was not kept" in captured.out and "not saved (give --out" in captured.out
    assert not re.search(r"\.csv", captured.err)  # no path of a file that is deleted at once
    kept = tmp_path / "kept.csv"
    assert (
        main(
            [
                "calibrate",
                "gyro",
                "--device",
                "sim",
                "--seconds",
                "4",
                "--keep-log",
                str(kept),
                "--save-profile",
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert kept.exists() and f"capture kept in {kept}" in captured.err
    assert "saved in the profile" in captured.out and "SIM-1056" in captured.out
