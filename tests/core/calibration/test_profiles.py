"""Device profiles: save/load, migration, damaged files set aside, header, applying to a device."""

from __future__ import annotations

import json

import numpy as np

from imuscope.core.devices.base import DeviceCapabilities
import pytest

from imuscope.core.config import profiles_dir
from imuscope.core.errors import LogFormatError
from imuscope.core.calibration.profiles import (
    PROFILE_VERSION,
    Profile,
    apply_to_device,
    load_profile,
    migrate_v0_to_v1,
    profile_path,
    save_profile,
)

COMPASS = {
    "offset_gauss": [0.1, -0.2, 0.05],
    "matrix": [[1.0, 0.02, 0.0], [0.02, 0.98, 0.0], [0.0, 0.0, 1.01]],
    "field_gauss": 0.49,
}


def test_new_profile_has_defaults_and_lives_in_the_config_folder(config_dir):
    profile = load_profile("301234")
    assert profile.path == config_dir / "profiles" / "301234.json"
    assert profile["profile_version"] == PROFILE_VERSION and profile["compass"] is None
    assert set(profile["zupt"]) == {"acc_tolerance_g", "gyro_threshold_dps", "window_s"}
    assert not profile.path.exists()  # loading never writes


def test_save_and_load_round_trip():
    profile = load_profile("301234")
    profile.set_compass(COMPASS)
    profile.set_gyro(
        {
            "offsets_dps": [0.05, -0.04, 0.06],
            "offsets_sigma_dps": [0.002] * 3,
            "drift_dps_per_s": [1e-5, 0, 0],
            "angle_drift_dps": [0.05, -0.04, 0.06],
        }
    )
    profile.set_latency({"latency_samples": 3.0, "latency_ms": 12.0, "sample_interval_ms": 4.0})
    save_profile(profile)
    again = load_profile("301234")
    assert again["compass"]["offset_gauss"] == COMPASS["offset_gauss"]
    assert again["gyro_offsets_dps"] == [0.05, -0.04, 0.06] and again["gyro_drift_dps_per_s"] == [
        1e-5,
        0,
        0,
    ]
    assert again["compass_latency_ms"] == 12.0 and again["compass_latency_samples"] == 3.0
    assert again.phidget13()["magField"] == pytest.approx(0.49)
    header = again.as_header()
    json.dumps(header)  # JSON-able for the log header
    assert header["compass"]["field_gauss"] == 0.49 and header["gyro_offsets_dps"] == [
        0.05,
        -0.04,
        0.06,
    ]
    # what processing reads from it: the correction and offsets, unless the device applied them
    from imuscope.core.calibration.apply import normalize_profile

    read_back = normalize_profile({"profile": header})
    np.testing.assert_allclose(read_back["compass"]["matrix"], COMPASS["matrix"])
    np.testing.assert_allclose(read_back["gyro_offsets_dps"], [0.05, -0.04, 0.06])
    applied = normalize_profile(
        {"profile": again.as_header(["compass correction", "gyro offsets"])}
    )
    assert "compass" not in applied and "gyro_offsets_dps" not in applied


def test_serial_cannot_escape_the_profiles_folder():
    assert profile_path("../../etc/passwd").parent == profiles_dir()


def test_v0_profile_is_migrated():
    old = {
        "serial": "300001",
        "compass_offset": [0.1, 0.2, 0.3],
        "compass_matrix": COMPASS["matrix"],
        "compass_field": 0.5,
        "gyro_offsets": [0.01, 0.02, 0.03],
        "latency_ms": 14.0,
        "zupt_gyro_dps": 3.0,
    }
    profile_path("300001").write_text(json.dumps(old))
    profile = load_profile("300001")
    assert profile.migrated_from == 0 and not profile.problems
    assert profile["profile_version"] == 1
    assert (
        profile["compass"]["offset_gauss"] == [0.1, 0.2, 0.3]
        and profile["compass"]["field_gauss"] == 0.5
    )
    assert (
        profile["gyro_offsets_dps"] == [0.01, 0.02, 0.03] and profile["compass_latency_ms"] == 14.0
    )
    assert profile["zupt"]["gyro_threshold_dps"] == 3.0 and "acc_tolerance_g" in profile["zupt"]
    save_profile(profile)
    assert json.loads(profile_path("300001").read_text())["profile_version"] == 1
    assert migrate_v0_to_v1({})["profile_version"] == 1  # an empty v0 migrates to an empty v1


@pytest.mark.parametrize(
    "content",
    [
        '{"profile_version": 1, "compass": ',
        "[1, 2]",
        '{"profile_version": 99}',
        '{"profile_version": 1, "compass": {"offset_gauss": [0,0,0], '
        '"matrix": [[0,0,0],[0,0,0],[0,0,0]], "field_gauss": 0.5}}',
    ],
)
def test_damaged_profile_is_reported_and_set_aside(content):
    path = profile_path("301234")
    path.write_text(content)
    profile = load_profile("301234")
    assert profile.problems and str(path) in profile.problems[0]
    aside = list(path.parent.glob("301234.json.damaged-*"))
    assert len(aside) == 1 and aside[0].read_text() == content  # kept, not replaced
    assert not path.exists()
    assert profile["compass"] is None


def test_damaged_profile_strict_raises_with_file_and_line():
    path = profile_path("301234")
    path.write_text('{\n "profile_version": 1,\n oops\n}')
    with pytest.raises(LogFormatError) as info:
        load_profile("301234", strict=True)
    assert info.value.line == 3 and "moved aside" in str(info.value)


class FakeDevice:
    """A device that declares a compass correction and nothing else."""

    capabilities = DeviceCapabilities(compass_correction=True)

    def __init__(self):
        self.params = None

    def set_compass_correction(self, params):
        self.params = params


def test_apply_to_device_uploads_the_13_numbers():
    profile = Profile("301234")
    profile.set_compass(COMPASS)
    device = FakeDevice()
    assert apply_to_device(profile, device) == ["compass correction"]
    raw = np.array([0.3, 0.1, -0.4])
    p = device.params
    m = np.array(
        [
            [p["gain0"], p["T0"], p["T1"]],
            [p["T2"], p["gain1"], p["T3"]],
            [p["T4"], p["T5"], p["gain2"]],
        ]
    )
    expected = np.array(COMPASS["matrix"]) @ (raw - COMPASS["offset_gauss"])
    np.testing.assert_allclose(
        p["magField"] * m @ (raw - [p["offset0"], p["offset1"], p["offset2"]]), expected
    )
