"""Accelerometer offsets and gains from the board held still on its faces
(``imuscope.core.calibration.accelerometer``), stored in the profile and applied by processing."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.calibration.accelerometer import calibrate_accelerometer, correct_accelerometer
from imuscope.core.logs import open_log, write_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.calibration.profile_changes import import_calibration
from imuscope.core.calibration.profiles import load_profile
from imuscope.core.simulator import ErrorModel, simulate


def _unit(seed: int) -> ErrorModel:
    rng = np.random.default_rng(seed)
    return ErrorModel(
        accel_bias_g=tuple(rng.uniform(-0.03, 0.03, 3)),
        accel_gain=tuple(1 + rng.uniform(-0.02, 0.02, 3)),
    )


@pytest.mark.parametrize("seed", range(5))
def test_the_offsets_and_gains_of_a_unit_are_found(seed):
    errors = _unit(seed)
    block = simulate("six-faces", duration_s=None, seed=seed, errors=errors)
    result = calibrate_accelerometer(block)
    assert result.accepted, result.reason
    assert np.abs(np.array(result.offset_g) - errors.accel_bias_g).max() < 0.2e-3  # 0.2 mg
    assert np.abs(np.array(result.gain) - errors.accel_gain).max() < 2e-4
    assert len(result.orientations) == 8 and result.redundancy == 2 and result.residual_mg < 0.1
    # every still orientation reads 1 g once corrected
    corrected = correct_accelerometer(np.array(result.orientations), result.offset_g, result.gain)
    np.testing.assert_allclose(np.linalg.norm(corrected, axis=1), 1.0, atol=0.3e-3)


def test_a_capture_that_cannot_give_one_says_what_is_missing():
    rest = calibrate_accelerometer(simulate("rest", 10.0, seed=1)).reason
    assert rest.startswith(
        "1 still orientation found, the x up, x down, y up, y down, z down faces never pointed up"
    )
    tumble = calibrate_accelerometer(simulate("calibration-tumble", None, seed=1))  # never still
    assert not tumble.accepted and "still orientation" in tumble.reason
    faces = simulate("six-faces", None, seed=1)
    rolls_only = calibrate_accelerometer(
        faces.slice_time(None, 26.0)
    )  # level, the rolls: never nose up or down
    assert (
        not rolls_only.accepted
        and "5 still orientations found, the x up, x down faces never" in rolls_only.reason
    )


def test_processing_applies_it_from_the_profile(tmp_path):
    errors = _unit(7)
    block = simulate("six-faces", duration_s=None, seed=7, errors=errors)
    calibration = calibrate_accelerometer(block).as_json()
    plain = process_block(block, engine="smooth", offline=True, zupt=False)
    profile = load_profile("ACC-1")
    profile.set_accelerometer(calibration)
    corrected = process_block(
        block, engine="smooth", offline=True, zupt=False, profile=profile.as_header()
    )
    # held still on a face: gravity-free acceleration is ~0 once the accelerometer is corrected
    holds = ~block.moving  # the simulator's truth: when the board is held still
    residual = lambda r: float(np.median(np.linalg.norm(r.lin_acc_mps2[holds], axis=1)))
    assert residual(plain) > 0.1 and residual(corrected) < 0.02


def test_one_command_from_the_device_to_the_profile_and_on_into_recordings(tmp_path, capsys):
    out = tmp_path / "acc.json"
    assert (
        main(["calibrate", "accelerometer", "--device", "sim", "--out", str(out), "--save-profile"])
        == 0
    )
    text = capsys.readouterr().out
    assert "accelerometer calibration: ACCEPTED" in text and "8 (from 10 holds)" in text
    stored = load_profile("SIM-1056")["accelerometer"]
    assert stored["gain"] == json.loads(out.read_text())["gain"] and stored["orientations"] == 8
    log = tmp_path / "after.csv"
    assert main(["record", str(log), "--seconds", "1", "--scenario", "rest"]) == 0
    assert (
        open_log(log).header["profile"]["accelerometer"]["gain"] == stored["gain"]
    )  # processing applies it
    assert main(["profile", "SIM-1056", "--forget", "accelerometer", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["accelerometer"] == "not calibrated"
    profile = load_profile("OTHER")
    assert (
        import_calibration(profile, out) == "accelerometer"
        and profile["accelerometer"]["gain"] == stored["gain"]
    )


def test_a_refused_capture_is_not_written_and_exits_3(tmp_path, capsys):
    still = tmp_path / "still.csv"
    write_log(still, simulate("rest", 5.0, seed=2), {"serial": "301234"})
    out = tmp_path / "acc.json"
    assert main(["calibrate", "accelerometer", str(still), "--out", str(out)]) == 3
    assert "REFUSED" in capsys.readouterr().out and not out.exists()
