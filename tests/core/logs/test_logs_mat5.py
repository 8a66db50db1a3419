"""The pure-Python MATLAB v5 reader against scipy.io.loadmat (the oracle on valid files) and
against a file that crashes scipy's compiled reader (segmentation fault, scipy 1.17)."""

from __future__ import annotations

import base64
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log
from imuscope.core.logs.mat5 import read_mat5
from tests.support.data import shared_data

# Found by tests/core/logs/test_logs_fuzz.py: a mutated BROAD-style .mat on which scipy.io.loadmat
# segfaults the interpreter. Never hand it to scipy in the suite.
SCIPY_CRASHER = zlib.decompress(
    base64.b64decode(
        "eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCC7NU3BJTVYwNFYwMLYyMbUyMVIw"
        "MjAyYyADMHr68gGpHYwMDGxAmoMBQoMAK5QvAMTMIKVAzA7Embml8ekNjAyjYIAByRFnVBqfmJzMwAlkj8YfA4N86+vAHfOU"
        "HQaKJifj5Samo8WficPA0gTATO6OxOBSXZpHpsuBgaJB0WjBhD8aWaDRCOLnF5TEF5YmloCikYEJ5v4P9gNLjwIigdS5CQNe"
        "koOSELBhMLAlOQBVpJJb"
    )
)


def shared_broad(name) -> Path:
    root = shared_data()
    path = root / "broad" / name
    if not path.exists():
        pytest.skip(f"shared dataset {path} not found (set IMUSCOPE_SHARED_DATA)")
    return path


def assert_like_scipy(path, keys):
    ours = read_mat5(path)
    theirs = scipy.io.loadmat(path)
    for key in keys:
        expected = np.asarray(theirs[key])
        if expected.dtype.kind in "US":
            assert str(ours[key]) == str(expected.reshape(-1)[0]), key
            continue
        assert ours[key].shape == expected.shape, key
        np.testing.assert_array_equal(ours[key], np.real(expected).astype(float), err_msg=key)


@pytest.mark.parametrize(
    "trial",
    [
        "01_undisturbed_slow_rotation_A.mat",
        "14_undisturbed_slow_translation_with_breaks_B.mat",
        "32_disturbed_attached_magnet_1cm.mat",
    ],
)
def test_broad_trials_read_like_scipy(trial):
    assert_like_scipy(
        shared_broad(trial),
        [
            "imu_gyr",
            "imu_acc",
            "imu_mag",
            "opt_quat",
            "opt_pos",
            "movement",
            "sampling_rate",
            "info",
        ],
    )


@pytest.mark.parametrize("compressed", [True, False])
def test_types_and_layouts_read_like_scipy(tmp_path, compressed):
    rng = np.random.default_rng(0)
    variables = {
        "doubles": rng.normal(size=(7, 3)),
        "singles": rng.normal(size=(3, 5)).astype(np.float32),
        "small_ints": np.arange(-6, 6, dtype=np.int16).reshape(3, 4),
        "bytes": np.arange(10, dtype=np.uint8).reshape(10, 1),
        "flags": np.array([[True, False, True]]),
        "big": np.arange(3, dtype=np.uint64) * 2**40,
        "scalar": 285.714,
        "cube": rng.normal(size=(2, 3, 4)),
        "text": "BROAD — info ü",
        "complex": np.array([[1 + 2j, 3 - 1j]]),
        "empty": np.zeros((0, 3)),
    }
    path = tmp_path / "types.mat"
    scipy.io.savemat(
        path,
        dict(variables, nested={"a": 1}, cells=np.array([[1, "x"]], dtype=object)),
        do_compression=compressed,
    )
    assert_like_scipy(path, list(variables))
    ours = read_mat5(path)
    assert "nested" not in ours and "cells" not in ours  # structs and cells are skipped


def _element(kind: int, payload: bytes, order: str) -> bytes:
    return struct.pack(order + "II", kind, len(payload)) + payload + b"\0" * ((-len(payload)) % 8)


def test_big_endian_file_built_from_the_format_spec(tmp_path):
    order = ">"
    values = np.array([[1.5, -2.0, 3.25]])  # 1×3 double, column-major on disk
    matrix = (
        _element(6, struct.pack(order + "II", 6, 0), order)  # array flags: class 6 = double
        + _element(5, struct.pack(order + "ii", 1, 3), order)  # dimensions 1×3
        + _element(1, b"v", order)  # name
        + _element(9, values.T.astype(order + "f8").tobytes(), order)
    )  # miDOUBLE data
    header = b"MATLAB 5.0 MAT-file, hand made".ljust(116, b" ") + b"\0" * 8 + b"\x01\x00" + b"MI"
    path = tmp_path / "be.mat"
    path.write_bytes(header + _element(14, matrix, order))
    np.testing.assert_array_equal(read_mat5(path)["v"], values)


def test_file_that_crashes_scipy_is_a_clear_error(tmp_path):
    path = tmp_path / "crasher.mat"
    path.write_bytes(SCIPY_CRASHER)
    with pytest.raises(LogFormatError, match="corrupt MAT-file") as info:
        open_log(path)
    assert str(path) in str(info.value)


def test_compression_bomb_is_refused(tmp_path, monkeypatch):
    import imuscope.core.logs.mat5 as mat5

    monkeypatch.setattr(mat5, "MAX_VARIABLE_BYTES", 1 << 16)
    path = tmp_path / "bomb.mat"
    scipy.io.savemat(path, {"imu_gyr": np.zeros((100_000, 3))}, do_compression=True)
    with pytest.raises(LogFormatError, match="expands beyond"):
        read_mat5(path)
