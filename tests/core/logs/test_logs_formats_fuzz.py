"""Bad bytes in the new formats: a mutated export file (or zip) loads or raises LogFormatError
naming the file — never another exception."""

from __future__ import annotations

import io
import zipfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log
from tests.support.formats import (
    Motion,
    asl_files,
    phyphox_files,
    repoimu_text,
    sensor_logger_files,
    xsens_text,
    ximu3_files,
)

FUZZ = settings(
    max_examples=60,
    deadline=20000,
    database=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)
MOTION = Motion(duration_s=2.0)


def _head(text: str, lines: int = 80) -> str:
    return "\n".join(text.splitlines()[:lines]) + "\n"


SINGLE = {
    "euroc.csv": _head(asl_files(MOTION)["mav0/imu0/data.csv"]),
    "xsens.txt": _head(xsens_text(MOTION)),
    "repoimu.csv": _head(repoimu_text(MOTION, hidden=(3, 5))),
    "phyphox.csv": _head(phyphox_files(MOTION)["Gyroscope.csv"]),
}
EXPORTS = {
    "sensor-logger": {k: _head(v) for k, v in sensor_logger_files(MOTION).items()},
    "x-imu3": {k: _head(v) for k, v in ximu3_files(MOTION).items()},
}


def mutate(data: bytes, edits) -> bytes:
    out = bytearray(data)
    for position, kind, value in edits:
        if not out:
            break
        i = position % len(out)
        if kind == 0:
            out[i] = value
        elif kind == 1:
            out.insert(i, value)
        else:
            del out[i]
    return bytes(out)


EDITS = st.lists(
    st.tuples(st.integers(0, 1 << 20), st.integers(0, 2), st.integers(0, 255)),
    min_size=1,
    max_size=12,
)


def _load_or_refuse(path):
    try:
        reader = open_log(path)
        reader.read_all()
    except LogFormatError as exc:
        assert str(path) in str(exc) or path.name in str(exc)


@pytest.mark.parametrize("name", sorted(SINGLE))
@FUZZ
@given(edits=EDITS)
def test_a_mutated_file_loads_or_is_refused(tmp_path, name, edits):
    path = tmp_path / name
    path.write_bytes(mutate(SINGLE[name].encode(), edits))
    _load_or_refuse(path)


@pytest.mark.parametrize("kind", sorted(EXPORTS))
@FUZZ
@given(member=st.integers(0, 20), edits=EDITS)
def test_a_mutated_export_zip_loads_or_is_refused(tmp_path, kind, member, edits):
    files = dict(EXPORTS[kind])
    name = sorted(files)[member % len(files)]
    files[name] = mutate(files[name].encode(), edits).decode("utf-8", errors="replace")
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for member_name, text in files.items():
            archive.writestr(member_name, text)
    path = tmp_path / "export.zip"
    path.write_bytes(
        buffer.getvalue() if member % 5 else mutate(buffer.getvalue(), edits)
    )  # now and then the zip itself
    _load_or_refuse(path)


def test_a_corrupt_deflate_stream_names_the_member(tmp_path):
    """zlib's own error (not a zipfile one) from a member whose compressed bytes were damaged."""
    path = tmp_path / "export.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, text in EXPORTS["x-imu3"].items():
            archive.writestr(name, text)
    with zipfile.ZipFile(path) as archive:
        info = next(i for i in archive.infolist() if i.filename.endswith("Inertial.csv"))
    data = bytearray(path.read_bytes())
    local_header = info.header_offset
    name_length = int.from_bytes(data[local_header + 26 : local_header + 28], "little")
    extra_length = int.from_bytes(data[local_header + 28 : local_header + 30], "little")
    start = local_header + 30 + name_length + extra_length
    data[start + 10 : start + 40] = bytes(range(30))  # garbage inside the deflate stream
    path.write_bytes(bytes(data))
    with pytest.raises(LogFormatError, match=r"export.zip!.*Inertial.csv"):
        open_log(path)
