"""Raw USB captures from users: arbitrary and mutated files either replay or raise LogFormatError."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imuscope.core.devices import open_device
from imuscope.core.devices.usb.raw_capture import read_capture, replay_capture
from imuscope.core.errors import LogFormatError


@pytest.fixture(scope="module")
def capture_bytes(tmp_path_factory):
    path = tmp_path_factory.mktemp("capture") / "walk.bin"
    with open_device(f"sim://?scenario=walk&usb=1&duration_s=1.5&raw={path}") as device:
        while not device.exhausted:
            device.read(0.05)
        device.zero_gyro()  # an event record in the capture
        for _ in range(5):
            device.read(0.05)
    data = path.read_bytes()
    assert len(replay_capture(path)) > 300
    return data


def replay_or_clear_error(path):
    try:
        block = replay_capture(path)
    except LogFormatError as exc:
        assert str(path) in str(exc)
        return None
    assert np.all(np.diff(block.time_s) >= 0)
    return block


FUZZ = settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@FUZZ
@given(data=st.data())
def test_mutated_captures_replay_or_raise_a_clear_error(capture_bytes, tmp_path, data):
    mutated = bytearray(capture_bytes)
    for _ in range(data.draw(st.integers(1, 12))):
        at = data.draw(st.integers(0, len(mutated) - 1))
        mutated[at] = data.draw(st.integers(0, 255))
    cut = data.draw(st.integers(8, len(mutated)))
    path = tmp_path / "mutated.bin"
    path.write_bytes(bytes(mutated[:cut]))
    replay_or_clear_error(path)


@FUZZ
@given(blob=st.binary(max_size=400))
def test_arbitrary_bytes_are_refused_clearly(tmp_path, blob):
    path = tmp_path / "arbitrary.bin"
    path.write_bytes(blob)
    with pytest.raises(LogFormatError):
        read_capture(path) if not blob.startswith(b"IMSCRAW1") else replay_capture(path)
