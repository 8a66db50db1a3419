"""A device's profile managed by hand (``imuscope.core.calibration.profile_changes``, ``imuscope profile``): calibration
files imported — ours and other tools' — refused ones kept out, calibrations forgotten, and what
is imported put in force on the next attach."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.calibration.compass_correction import CompassCorrection
from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log, write_log
from imuscope.core.calibration.profile_changes import (
    forget_calibration,
    import_calibration,
    profile_facts,
)
from imuscope.core.calibration.profiles import load_profile, profile_path, save_profile
from imuscope.core.simulator import ErrorModel, simulate
from tests.support.recordings import tumble_then_rotate


@pytest.fixture(scope="module")
def calibrations(tmp_path_factory):
    """Calibration files as `imuscope calibrate --out` writes them, and one it refused."""
    folder = tmp_path_factory.mktemp("calibrations")
    errors = ErrorModel(hard_iron_gauss=(0.12, -0.05, 0.2), compass_delay_ms=12.0)
    still, tumble, rotate = folder / "still.csv", folder / "tumble.csv", folder / "rotate.csv"
    write_log(still, simulate("rest", 10.0, seed=3, errors=errors), {"serial": "301234"})
    write_log(tumble, tumble_then_rotate(3, errors), {"serial": "301234"})
    write_log(rotate, simulate("rotate", 20.0, seed=3, errors=errors), {"serial": "301234"})
    out = {}
    for kind, log in (("gyro", still), ("compass", tumble), ("latency", rotate)):
        out[kind] = folder / f"{kind}.json"
        assert main(["calibrate", kind, str(log), "--out", str(out[kind])]) == 0
    refused = json.loads(out["gyro"].read_text())
    refused.update(accepted=False, reason="the board moved")
    out["refused"] = folder / "refused.json"
    out["refused"].write_text(json.dumps(refused))
    return out


def test_each_kind_of_calibration_file_goes_into_its_place(calibrations):
    profile = load_profile("301234")
    assert [
        import_calibration(profile, calibrations[k]) for k in ("gyro", "compass", "latency")
    ] == ["gyro", "compass", "latency"]
    gyro, compass, latency = (
        json.loads(calibrations[k].read_text()) for k in ("gyro", "compass", "latency")
    )
    assert profile["gyro_offsets_dps"] == gyro["offsets_dps"]
    assert (
        profile["compass"]["offset_gauss"] == compass["offset_gauss"]
        and profile["compass"]["metrics"]
    )
    assert profile["compass_latency_samples"] == pytest.approx(latency["latency_samples"])
    facts = profile_facts(profile)
    assert (
        facts["gyro"]["offsets_dps"] == gyro["offsets_dps"]
        and facts["compass"]["model"] == compass["stage"]
    )


@pytest.mark.parametrize("form", ["phidget13", "fusion", "magneto"])
def test_another_tools_compass_correction_is_imported_as_the_same_correction(
    calibrations, tmp_path, form
):
    ours = json.loads(calibrations["compass"].read_text())
    other = tmp_path / f"{form}.json"
    other.write_text(json.dumps(ours[form]))  # that tool's own file: only its numbers
    profile = load_profile("301234")
    assert import_calibration(profile, other) == "compass"
    raw = np.random.default_rng(1).normal(0.0, 0.5, (200, 3))
    expected = CompassCorrection.from_dict(ours).apply(raw)
    got = profile.compass_correction().apply(raw)
    direction = lambda v: (
        v / np.linalg.norm(v, axis=1, keepdims=True)
    )  # a form without the field strength
    np.testing.assert_allclose(direction(got), direction(expected), atol=1e-6)
    assert profile["compass"]["provenance"] == {"imported_from": other.name}


def test_a_refused_or_unusable_file_is_kept_out_with_the_reason(calibrations, tmp_path):
    profile = load_profile("301234")
    with pytest.raises(LogFormatError, match="refused \\(the board moved\\)"):
        import_calibration(profile, calibrations["refused"])
    nonsense = tmp_path / "nonsense.json"
    nonsense.write_text('{"hello": 1}')
    with pytest.raises(LogFormatError, match="nonsense.json.*not a calibration imuscope can use"):
        import_calibration(profile, nonsense)
    assert profile["gyro_offsets_dps"] is None and profile["compass"] is None


def test_forgetting_takes_out_exactly_that_calibration(calibrations):
    profile = load_profile("301234")
    for kind in ("gyro", "compass"):
        import_calibration(profile, calibrations[kind])
    assert forget_calibration(profile, "gyro") and not forget_calibration(profile, "latency")
    header = profile.as_header()
    assert "gyro_offsets_dps" not in header and "compass" in header
    assert profile_facts(profile)["gyro"] == "not calibrated"
    with pytest.raises(ValueError, match="one of: compass, accelerometer, gyro, latency"):
        forget_calibration(profile, "barometer")


def test_imuscope_profile_imports_forgets_and_the_next_recording_has_it(
    calibrations, tmp_path, capsys
):
    assert main(["profile", "SIM-1056", "--import", str(calibrations["gyro"]), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    offsets = json.loads(calibrations["gyro"].read_text())["offsets_dps"]
    assert shown["gyro"]["offsets_dps"] == offsets and shown["changes"][0].startswith(
        "gyro calibration imported"
    )
    # the simulator's profile is put in force on attach: the recording's header says so
    log = tmp_path / "after.csv"
    assert main(["record", str(log), "--seconds", "1", "--scenario", "rest"]) == 0
    assert open_log(log).header["calibration"]["host"]["gyro_offsets_dps"] == pytest.approx(offsets)
    capsys.readouterr()
    assert main(["profile", "SIM-1056", "--forget", "gyro"]) == 0
    assert "gyro calibration forgotten" in capsys.readouterr().err
    assert load_profile("SIM-1056")["gyro_offsets_dps"] is None


def test_a_bad_import_changes_nothing(calibrations, capsys):
    profile = load_profile("301234")
    import_calibration(profile, calibrations["gyro"])
    save_profile(profile)
    before = profile_path("301234").read_bytes()
    assert (
        main(
            [
                "profile",
                "301234",
                "--import",
                str(calibrations["compass"]),
                "--import",
                str(calibrations["refused"]),
            ]
        )
        == 2
    )
    assert "not imported" in capsys.readouterr().err
    assert profile_path("301234").read_bytes() == before  # not even the good first file


def test_a_forgotten_calibration_is_taken_off_the_device_it_was_put_on(calibrations):
    """Through the USB driver: the compass correction and the offsets go on, then off again."""
    from imuscope.core.calibration.phidget13 import Phidget13Correction
    from imuscope.core.devices import open_device
    from imuscope.core.calibration.profiles import apply_to_device

    profile = load_profile("SIM-1056")
    for kind in ("gyro", "compass"):
        import_calibration(profile, calibrations[kind])
    with open_device("sim://?usb=1&scenario=rest&realtime=0&duration_s=5") as device:
        applied = apply_to_device(profile, device)
        device.read(0.5)  # settings take effect with the next read
        host = device.info.calibration["host"]
        assert applied == ["compass correction", "gyro offsets"]
        assert host["gyro_offsets_dps"] == pytest.approx(profile["gyro_offsets_dps"])
        assert host["compass_correction_phidget13"] != Phidget13Correction.identity().as_phidget13()
        forget_calibration(profile, "gyro")
        forget_calibration(profile, "compass")
        assert apply_to_device(profile, device, previously_applied=applied) == []
        device.read(0.5)
        host = device.info.calibration["host"]
        assert host["gyro_offsets_dps"] == [0.0, 0.0, 0.0]
        assert (
            host["compass_correction_phidget13"] == Phidget13Correction.identity().as_phidget13()
        )  # none
