"""Property-based bad input (issue 7): every reader, fed arbitrary or mutated bytes, either loads
a sane log or raises LogFormatError naming the file — never another exception, never a hang."""

from __future__ import annotations

import gzip
import io
import zipfile
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import CsvV1Writer, open_log
from imuscope.core.samples import SampleBlock

FUZZ = settings(
    max_examples=120,
    deadline=10000,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def small_block(n=12) -> SampleBlock:
    rng = np.random.default_rng(0)
    block = SampleBlock(
        np.arange(n) * 0.004,
        rng.normal(size=(n, 3)),
        rng.normal(size=(n, 3)) * 50,
        rng.normal(size=(n, 3)) * 0.3,
        true_quat=np.tile([1.0, 0, 0, 0], (n, 1)),
        true_pos_m=np.zeros((n, 3)),
        moving=np.arange(n) % 2 == 0,
    )
    block.mag_gauss[3] = np.nan
    block.mag_valid[3] = False
    block.gyro_valid[5] = False
    return block


def csv_v1_bytes() -> bytes:
    stream = io.StringIO()
    with CsvV1Writer(
        stream,
        {
            "device": "PhidgetSpatial 3/3/3 1056",
            "serial": 301234,
            "calibration": {"offset": [1, 2, 3]},
        },
    ) as writer:
        writer.write(small_block())
    return stream.getvalue().encode()


XIO_BYTES = (
    "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
    "Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n"
    + "".join(f"{i * 0.01:.3f},0.1,-0.2,0.3,0.001,-0.02,0.99,15.3,0.43,-41.1\n" for i in range(12))
).encode()


def mat_bytes(tmp: Path) -> bytes:
    path = tmp / "seed.mat"
    n = 16
    scipy.io.savemat(
        path,
        {
            "imu_gyr": np.zeros((n, 3)),
            "imu_acc": np.tile([0, 0, 9.81], (n, 1)),
            "imu_mag": np.tile([20.0, 0, -40], (n, 1)),
            "opt_quat": np.tile([1.0, 0, 0, 0], (n, 1)),
            "opt_pos": np.zeros((n, 3)),
            "movement": np.ones((n, 1), np.uint8),
            "sampling_rate": np.array([[285.7]]),
        },
        do_compression=False,
    )
    return path.read_bytes()


def hdf5_bytes(tmp: Path) -> bytes:
    path = tmp / "seed.hdf5"
    with h5py.File(path, "w") as handle:
        handle["imu_gyr"] = np.zeros((3, 16))
        handle["imu_acc"] = np.tile([0, 0, 9.81], (16, 1)).T
        handle["sampling_rate"] = np.array([[285.7]])
    return path.read_bytes()


def npz_bytes() -> bytes:
    stream = io.BytesIO()
    np.savez(
        stream,
        gyr=np.zeros((16, 3), np.float32),
        acc=np.tile([0, 0, 9.81], (16, 1)).astype(np.float32),
        mag=np.ones((16, 3), np.float32),
        sampling_rate=np.float64(285.7),
    )
    return stream.getvalue()


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz-seeds")
    csv = csv_v1_bytes()
    return {
        "csv": csv,
        "csv.gz": gzip.compress(csv),
        "xio": XIO_BYTES,
        "mat": mat_bytes(tmp),
        "hdf5": hdf5_bytes(tmp),
        "npz": npz_bytes(),
        "dir": tmp,
    }


def load_or_refuse(path: Path) -> None:
    """The property: a sane block, or LogFormatError naming the file."""
    try:
        reader = open_log(path)
        blocks = list(reader.iter_blocks(chunk_samples=5))
        block = SampleBlock.concat(blocks)
        whole = reader.read_all()
    except LogFormatError as error:
        assert str(path) in str(error)
        return
    assert len(whole) == len(block)
    assert np.all(np.isfinite(block.time_s)) and np.all(np.diff(block.time_s) >= 0)
    for sensor in ("acc", "gyro", "mag"):
        valid = getattr(block, f"{sensor}_valid")
        values = getattr(block, {"acc": "acc_g", "gyro": "gyro_dps", "mag": "mag_gauss"}[sensor])
        assert np.all(np.isfinite(values[valid]))
    assert isinstance(reader.warnings, list)


# --- mutation strategies --------------------------------------------------------------------
NASTY_CELLS = [
    "",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e999",
    "abc",
    "0x10",
    "#",
    " ",
    "\x00",
    "1,2",
    "--1",
    "9" * 400,
    "1e-400",
    "+",
    ".",
    "∞",
    "\ufeff1",
]


@st.composite
def byte_mutations(draw, data: bytes) -> bytes:
    data = bytearray(data)
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["flip", "insert", "delete", "truncate"]))
        if not data:
            break
        position = draw(st.integers(0, len(data) - 1))
        if kind == "flip":
            data[position] = draw(st.integers(0, 255))
        elif kind == "insert":
            data[position:position] = draw(st.binary(min_size=1, max_size=8))
        elif kind == "delete":
            del data[position : position + draw(st.integers(1, 16))]
        else:
            del data[position:]
    return bytes(data)


@st.composite
def line_mutations(draw, data: bytes) -> bytes:
    lines = data.decode().split("\n")
    for _ in range(draw(st.integers(1, 4))):
        if not lines:
            break
        index = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["cell", "drop", "duplicate", "swap", "cut"]))
        if kind == "cell":
            cells = lines[index].split(",")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(NASTY_CELLS))
            lines[index] = ",".join(cells)
        elif kind == "drop":
            del lines[index]
        elif kind == "duplicate":
            lines.insert(index, lines[index])
        elif kind == "swap" and index + 1 < len(lines):
            lines[index], lines[index + 1] = lines[index + 1], lines[index]
        elif kind == "cut":
            lines = lines[:index] + [lines[index][: draw(st.integers(0, len(lines[index])))]]
    return "\n".join(lines).encode("utf-8", errors="surrogatepass")


def write_case(seeds, name: str, data: bytes) -> Path:
    path = seeds["dir"] / name
    path.write_bytes(data)
    return path


# --- the properties -------------------------------------------------------------------------
@FUZZ
@given(data=st.binary(max_size=600))
def test_arbitrary_bytes(seeds, data):
    load_or_refuse(write_case(seeds, "arbitrary.bin", data))


@FUZZ
@given(
    prefix=st.sampled_from(
        [
            b"# imuscope log v1\n",
            b"\x1f\x8b",
            b"PK\x03\x04",
            b"MATLAB 5.0 MAT-file",
            b"\x89HDF\r\n\x1a\n",
            b"Time (s),Gyroscope X (deg/s)\n",
        ]
    ),
    data=st.binary(max_size=400),
)
def test_arbitrary_bytes_behind_each_magic(seeds, prefix, data):
    load_or_refuse(write_case(seeds, "magic.bin", prefix + data))


@FUZZ
@given(data=st.data())
def test_csv_v1_line_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "lines.csv", data.draw(line_mutations(seeds["csv"]))))


@FUZZ
@given(data=st.data())
def test_csv_v1_byte_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "bytes.csv", data.draw(byte_mutations(seeds["csv"]))))


@FUZZ
@given(data=st.data())
def test_csv_v1_gzip_byte_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "bytes.csv.gz", data.draw(byte_mutations(seeds["csv.gz"]))))


@FUZZ
@given(data=st.data())
def test_xio_line_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "lines_xio.csv", data.draw(line_mutations(seeds["xio"]))))


@FUZZ
@given(data=st.data())
def test_xio_byte_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "bytes_xio.csv", data.draw(byte_mutations(seeds["xio"]))))


@FUZZ
@given(data=st.data())
def test_broad_mat_byte_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "bytes.mat", data.draw(byte_mutations(seeds["mat"]))))


@settings(FUZZ, max_examples=80)
@given(data=st.data())
def test_broad_hdf5_byte_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "bytes.hdf5", data.draw(byte_mutations(seeds["hdf5"]))))


@FUZZ
@given(data=st.data())
def test_npz_byte_mutations(seeds, data):
    load_or_refuse(write_case(seeds, "bytes.npz", data.draw(byte_mutations(seeds["npz"]))))


@FUZZ
@given(
    shape=st.lists(st.integers(0, 2**40), min_size=1, max_size=3),
    dtype=st.sampled_from(["<f8", "<f4", "|u1", "|O", "<U4"]),
)
def test_npz_with_forged_member_headers(seeds, shape, dtype):
    """A member whose .npy header claims any shape/dtype: refused before numpy allocates it."""
    header = {"descr": dtype, "fortran_order": False, "shape": tuple(shape)}
    stream = io.BytesIO()
    np.lib.format.write_array_header_1_0(stream, header)
    member = stream.getvalue() + b"\0" * 64
    archive_bytes = io.BytesIO()
    with zipfile.ZipFile(archive_bytes, "w") as archive:
        archive.writestr("gyr.npy", member)
        archive.writestr("acc.npy", member)
        archive.writestr("sampling_rate.npy", member)
    load_or_refuse(write_case(seeds, "forged.npz", archive_bytes.getvalue()))


@pytest.fixture(scope="module")
def long_csv(seeds):
    """A ~200 kB log, large enough that a seek bisects the file instead of reading it."""
    n = 2500
    block = SampleBlock(
        np.arange(n) * 0.004, np.zeros((n, 3)), np.zeros((n, 3)), np.full((n, 3), 0.3)
    )
    stream = io.StringIO()
    with CsvV1Writer(stream, {"device": "x"}) as writer:
        writer.write(block)
    return stream.getvalue().encode()


@settings(FUZZ, max_examples=60)
@given(data=st.data(), start_s=st.floats(-1.0, 12.0))
def test_seek_into_mutated_long_log(seeds, long_csv, data, start_s):
    path = write_case(seeds, "long.csv", data.draw(byte_mutations(long_csv)))
    try:
        reader = open_log(path)
        block = SampleBlock.concat(list(reader.iter_blocks(chunk_samples=700, start_s=start_s)))
        reader.end_time_s()
    except LogFormatError as error:
        assert str(path) in str(error)
        return
    assert len(block) == 0 or block.time_s[0] >= start_s
    assert np.all(np.diff(block.time_s) >= 0)
