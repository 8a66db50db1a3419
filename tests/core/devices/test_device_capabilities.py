"""Each device declares what it can be asked (imuscope.core.devices.base.DeviceCapabilities): callers ask
instead of probing, and asking for what a device does not declare is a clear DeviceError."""

from __future__ import annotations

import pytest

from imuscope.core.devices import open_device
from imuscope.core.devices.base import UnsupportedOperation
from imuscope.core.errors import DeviceError
from imuscope.core.logs import CsvV1Writer
from imuscope.core.calibration.profiles import Profile, apply_to_device
from imuscope.core.simulator import simulate


@pytest.fixture
def replay_url(tmp_path):
    log = tmp_path / "walk.csv"
    with CsvV1Writer(log, {"device": "PhidgetSpatial 3/3/3 1056"}) as writer:
        writer.write(simulate("walk", duration_s=1.0, seed=1))
    return f"replay://{log}"


def test_the_simulator_and_the_simulated_usb_1056_take_every_setting_and_have_truth():
    for url in ("sim://?scenario=rest&seed=1", "sim://?scenario=rest&seed=1&usb=1"):
        capabilities = open_device(url).capabilities
        assert (
            capabilities.zero_gyro and capabilities.gyro_offsets and capabilities.compass_correction
        )
        assert capabilities.data_interval and capabilities.ground_truth, url


def test_a_replay_takes_no_setting_and_says_so_by_name(replay_url):
    device = open_device(replay_url)
    capabilities = device.capabilities
    assert not (
        capabilities.zero_gyro or capabilities.gyro_offsets or capabilities.compass_correction
    )
    for ask in (
        device.zero_gyro,
        lambda: device.set_gyro_offsets([0.1, 0, 0]),
        lambda: device.set_compass_correction(None),
    ):
        with pytest.raises(UnsupportedOperation, match="replay devices cannot") as caught:
            ask()
        assert isinstance(caught.value, DeviceError) and replay_url in str(caught.value)
    assert device.gyro_zero_status == ("idle", "")


def test_a_profile_is_applied_only_where_the_device_declares_it(replay_url):
    profile = Profile("sim", {"gyro_offsets_dps": [0.1, -0.2, 0.05]})
    assert apply_to_device(profile, open_device(replay_url)) == []
    with open_device("sim://?scenario=rest&seed=1") as device:
        assert apply_to_device(profile, device) == ["gyro offsets"]
