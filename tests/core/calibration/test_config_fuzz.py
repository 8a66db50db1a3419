"""Profiles and calibration files from disk: arbitrary and mutated content either loads or gives a
clear LogFormatError (profiles: reported and moved aside) — never another exception."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imuscope.core.calibration.compass_formats import load_calibration, save_calibration
from imuscope.core.errors import LogFormatError
from imuscope.core.calibration.profiles import load_profile, profile_path, save_profile

FUZZ = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)

CALIBRATION = {
    "offset_gauss": [0.1, -0.2, 0.05],
    "matrix": [[1.0, 0.02, 0.0], [0.02, 0.98, 0.0], [0.0, 0.0, 1.01]],
    "field_gauss": 0.49,
    "phidget13": None,
}

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.integers()
    | st.text(max_size=8),
    lambda children: (
        st.lists(children, max_size=4)
        | st.dictionaries(
            st.sampled_from(
                [
                    "offset_gauss",
                    "matrix",
                    "field_gauss",
                    "phidget13",
                    "magField",
                    "softIronMatrix",
                    "hardIronOffset",
                    "A_inv",
                    "b",
                    "fusion",
                    "magneto",
                    "compass",
                    "gyro_offsets_dps",
                    "zupt",
                    "profile_version",
                    "x",
                ]
            ),
            children,
            max_size=5,
        )
    ),
    max_leaves=20,
)


def mutate(data: bytes, draw) -> bytes:
    out = bytearray(data)
    for _ in range(draw(st.integers(1, 6))):
        out[draw(st.integers(0, len(out) - 1))] = draw(st.integers(0, 255))
    return bytes(out[: draw(st.integers(0, len(out)))])


@FUZZ
@given(data=st.data())
def test_calibration_files_load_or_raise_a_clear_error(tmp_path, data):
    path = tmp_path / "cal.json"
    choice = data.draw(st.integers(0, 2))
    if choice == 0:
        path.write_text(json.dumps(data.draw(json_values)))
    elif choice == 1:
        save_calibration(path, CALIBRATION)
        path.write_bytes(mutate(path.read_bytes(), data.draw))
    else:
        path.write_bytes(data.draw(st.binary(max_size=200)))
    try:
        correction = load_calibration(path)
    except LogFormatError as exc:
        assert str(path) in str(exc)
    else:
        assert np.all(np.isfinite(correction.matrix)) and correction.field_gauss > 0


@FUZZ
@given(data=st.data())
def test_profiles_load_or_are_set_aside_with_a_report(config_dir, data):
    serial = "301234"
    path = profile_path(serial)
    if data.draw(st.booleans()):
        profile = load_profile(serial)
        profile.set_compass({k: v for k, v in CALIBRATION.items() if k != "phidget13"})
        profile.set_gyro({"offsets_dps": [0.05, -0.04, 0.06]})
        save_profile(profile)
        path.write_bytes(mutate(path.read_bytes(), data.draw))
    else:
        path.write_text(json.dumps(data.draw(json_values)))
    before = path.read_bytes()
    loaded = load_profile(serial)  # never raises: a damaged file is reported and moved aside
    if loaded.problems:
        assert str(path) in loaded.problems[0]
        moved = sorted(path.parent.glob(path.name + ".damaged-*"))
        assert moved and moved[-1].read_bytes() == before  # kept for the user, never replaced
        assert not path.exists()
    else:
        assert loaded["zupt"] is not None
    for leftover in path.parent.glob("*"):
        leftover.unlink()
    with pytest.raises(LogFormatError):
        path.write_bytes(b"{not json")
        load_profile(serial, strict=True)
