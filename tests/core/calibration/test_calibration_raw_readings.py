"""Calibrations are measured on raw readings: the host-side corrections a 1056 stream (and so
its logs) already carries are undone first, or a second calibration would undo the first."""

from __future__ import annotations

import json

import numpy as np

from imuscope.app.cli import main
from imuscope.core.calibration.raw_readings import host_corrections, undo_host_corrections
from imuscope.core.devices.host_corrections import HostCorrections
from imuscope.core.simulator import simulate

PHIDGET13 = [0.5, 0.01, -0.02, 0.03, 1.1, 0.9, 1.05, 0.01, 0.02, -0.01, 0.03, 0.0, 0.02]


def test_undoing_the_drivers_corrections_gives_back_the_measured_samples():
    measured = simulate("calibration-tumble", duration_s=5.0, seed=1)
    assert (~measured.mag_valid).any()  # compass dropouts and flagged samples are in there
    corrections = HostCorrections()
    corrections.request_gyro_offsets([0.1, -0.2, 0.3])
    corrections.request_compass_correction(PHIDGET13)
    corrections.apply_pending()
    corrected = corrections.apply(measured.take(slice(None)))
    assert np.abs(corrected.gyro_dps - measured.gyro_dps).max() > 0.09  # it did change them
    # as a CSV v1 header holds it: JSON text
    host = host_corrections(json.dumps({"host": corrections.as_dict(), "simulator": {"seed": 1}}))
    raw = undo_host_corrections(corrected, host)
    np.testing.assert_allclose(raw.gyro_dps, measured.gyro_dps, atol=1e-12)
    np.testing.assert_allclose(raw.mag_gauss, measured.mag_gauss, atol=1e-12, equal_nan=True)


def test_nothing_to_undo_leaves_the_block_as_it_is():
    block = simulate("rest", duration_s=1.0, seed=1)
    identity = {
        "gyro_offsets_dps": [0.0, 0.0, 0.0],
        "compass_correction_phidget13": dict(
            zip(
                (
                    "magField",
                    "offset0",
                    "offset1",
                    "offset2",
                    "gain0",
                    "gain1",
                    "gain2",
                    "T0",
                    "T1",
                    "T2",
                    "T3",
                    "T4",
                    "T5",
                ),
                [1, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0],
            )
        ),
    }
    assert undo_host_corrections(block, identity) is block
    assert undo_host_corrections(block, host_corrections({"simulator": {}})) is block
    assert host_corrections("not json") == {}


def test_recalibrating_from_a_log_recorded_with_the_offsets_in_force_finds_the_same_offsets(
    tmp_path, capsys
):
    url = "sim://?scenario=rest&seed=3&duration_s=20"
    first, second = tmp_path / "first.csv", tmp_path / "second.csv"
    assert main(["record", str(first), "--seconds", "20", "--device", url]) == 0
    assert main(["calibrate", "gyro", str(first), "--save-profile", "SIM-1056", "--json"]) == 0
    capsys.readouterr()
    # the profile's offsets are now applied by the device on attach: the second log is corrected
    assert main(["record", str(second), "--seconds", "20", "--device", url]) == 0
    capsys.readouterr()
    header_line = next(
        line for line in second.read_text().splitlines() if line.startswith("# calibration:")
    )
    calibration = json.loads(header_line.split(":", 1)[1])
    in_force = np.array(calibration["host"]["gyro_offsets_dps"])
    true_bias = np.array(calibration["simulator"]["errors"]["gyro_bias_dps"])
    assert np.abs(in_force - true_bias).max() < 0.005
    assert main(["calibrate", "gyro", str(second), "--json"]) == 0
    again = np.array(json.loads(capsys.readouterr().out)["offsets_dps"])
    # the raw bias again, not the ~0 left over after the correction (which, saved, would undo it)
    assert np.abs(again - true_bias).max() < 0.005
