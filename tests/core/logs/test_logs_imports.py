"""Imports of public formats: x-io CSV, BROAD .mat/.hdf5, VQF .npz — units, truth, refusals.

Oracles are independent readers of the same files (numpy.genfromtxt, scipy.io.loadmat,
numpy.load) and physics (|acc| ≈ 1 g at rest, Earth's field 0.2–0.7 G).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.io

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log, read_log
from imuscope.core.samples import GRAVITY_MPS2
from tests.support.data import shared_data


def data_file(*parts) -> Path:
    path = shared_data().joinpath(*parts)
    if not path.exists():
        pytest.skip(f"shared dataset {path} not found (set IMUSCOPE_SHARED_DATA)")
    return path


BROAD_TRIAL = ("broad", "01_undisturbed_slow_rotation_A.mat")


def rest_acc_norm_g(block, seconds=0.5) -> float:
    mask = block.time_s < block.time_s[0] + seconds
    return float(np.mean(np.linalg.norm(block.acc_g[mask], axis=1)))


def median_field_gauss(block) -> float:
    return float(np.median(np.linalg.norm(block.mag_gauss[block.mag_valid], axis=1)))


# --- x-io CSV -----------------------------------------------------------------------------
def test_xio_fusion_recording_in_device_units():
    path = data_file("xio-fusion", "sensor_data.csv")
    reader = open_log(path)
    assert reader.format == "xio-csv"
    block = reader.read_all()
    oracle = np.genfromtxt(path, delimiter=",", skip_header=1)
    assert len(block) == oracle.shape[0]
    np.testing.assert_array_equal(block.time_s, oracle[:, 0])
    np.testing.assert_array_equal(block.gyro_dps, oracle[:, 1:4])  # already °/s
    np.testing.assert_array_equal(block.acc_g, oracle[:, 4:7])  # already g
    np.testing.assert_allclose(block.mag_gauss, oracle[:, 7:10] / 100.0)  # µT → gauss
    assert abs(rest_acc_norm_g(block) - 1.0) < 0.02
    assert 0.2 < median_field_gauss(block) < 0.7
    assert reader.warnings == []


def test_xio_gait_has_no_compass_and_keeps_zero_dt_rows():
    path = data_file("xio-gait", "short_walk.csv")
    block = read_log(path)
    oracle = np.genfromtxt(path, delimiter=",", skip_header=1)
    assert len(block) == oracle.shape[0]
    assert not block.has_sensor("mag")
    assert (
        np.count_nonzero(np.diff(block.time_s) == 0)
        == np.count_nonzero(np.diff(oracle[:, 0]) == 0)
        > 0
    )
    assert abs(rest_acc_norm_g(block) - 1.0) < 0.03


def test_xio_style_with_other_units_and_columns(tmp_path):
    path = tmp_path / "x.txt"
    path.write_text(
        "Timestamp (us),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2),"
        "Gyroscope X (rad/s),Gyroscope Y (rad/s),Gyroscope Z (rad/s),Temperature (degC)\n"
        "1000,0,0,9.80665,0,0,3.141592653589793,25\n2000,0,0,9.80665,0,0,0,25.5\n"
    )
    block = read_log(path)
    np.testing.assert_allclose(block.time_s, [0.001, 0.002])
    np.testing.assert_allclose(block.acc_g[0], [0, 0, 1])
    np.testing.assert_allclose(block.gyro_dps[0], [0, 0, 180])
    assert block.extra["Temperature (degC)"].tolist() == [25, 25.5]


def test_xio_bad_cell_names_line_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)\n0,1,2,3\n0.1,1,x2,3\n"
    )
    with pytest.raises(LogFormatError) as info:
        read_log(path)
    assert (
        info.value.line == 3
        and info.value.column == "Gyroscope Y (deg/s)"
        and "'x2'" in str(info.value)
    )


def test_xio_time_backwards(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)\n0.2,1,2,3\n0.1,1,2,3\n"
    )
    with pytest.raises(LogFormatError, match="backwards") as info:
        read_log(path)
    assert info.value.line == 3


# --- BROAD --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def broad_mat():
    path = data_file(*BROAD_TRIAL)
    return path, scipy.io.loadmat(path)


def check_broad(block, header, mat):
    rate = float(mat["sampling_rate"][0, 0])
    n = mat["imu_gyr"].shape[0]
    assert len(block) == n
    np.testing.assert_allclose(block.time_s, np.arange(n) / rate)
    np.testing.assert_allclose(block.acc_g * GRAVITY_MPS2, mat["imu_acc"])
    np.testing.assert_allclose(np.deg2rad(block.gyro_dps), mat["imu_gyr"])
    np.testing.assert_allclose(block.mag_gauss * 100.0, mat["imu_mag"])
    np.testing.assert_array_equal(np.isnan(block.true_quat), np.isnan(mat["opt_quat"]))
    np.testing.assert_allclose(block.true_quat, mat["opt_quat"])
    np.testing.assert_allclose(block.true_pos_m, mat["opt_pos"])
    np.testing.assert_array_equal(block.moving, mat["movement"][:, 0] == 1)
    assert header["sampling_rate_hz"] == pytest.approx(rate)
    still = ~block.moving
    assert abs(np.mean(np.linalg.norm(block.acc_g[still], axis=1)) - 1.0) < 0.03
    assert 0.2 < median_field_gauss(block) < 0.7


def test_broad_mat_with_ground_truth(broad_mat):
    path, mat = broad_mat
    reader = open_log(path)
    assert reader.format == "broad-mat"
    check_broad(reader.read_all(), reader.header, mat)


@pytest.mark.parametrize("transposed", [True, False], ids=["matlab-v7.3-layout", "row-major"])
def test_broad_hdf5_in_either_orientation(tmp_path, broad_mat, transposed):
    _, mat = broad_mat
    path = tmp_path / "trial.hdf5"
    with h5py.File(path, "w") as handle:
        for key in (
            "imu_gyr",
            "imu_acc",
            "imu_mag",
            "opt_quat",
            "opt_pos",
            "movement",
            "sampling_rate",
        ):
            handle[key] = mat[key].T if transposed else mat[key]
    reader = open_log(path)
    assert reader.format == "broad-hdf5"
    check_broad(reader.read_all(), reader.header, mat)


def test_matlab_v73_file_with_user_block_is_detected(tmp_path, broad_mat):
    _, mat = broad_mat
    path = tmp_path / "trial.mat"
    with h5py.File(path, "w", userblock_size=512) as handle:
        for key in ("imu_gyr", "imu_acc", "sampling_rate"):
            handle[key] = mat[key][:100].T if key != "sampling_rate" else mat[key]
    with open(path, "r+b") as raw:
        raw.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 .")
    block = read_log(path)
    assert len(block) == 100 and not block.has_sensor("mag") and not block.has_truth


def test_mat_without_broad_keys_is_refused(tmp_path):
    path = tmp_path / "other.mat"
    scipy.io.savemat(path, {"x": np.zeros((3, 3))})
    with pytest.raises(LogFormatError, match="missing imu_gyr"):
        open_log(path)


def test_broad_arrays_of_different_length_are_refused(tmp_path):
    path = tmp_path / "bad.mat"
    scipy.io.savemat(
        path, {"imu_gyr": np.zeros((10, 3)), "imu_acc": np.zeros((9, 3)), "sampling_rate": 100.0}
    )
    with pytest.raises(LogFormatError, match="imu_acc"):
        open_log(path)


# --- VQF npz ------------------------------------------------------------------------------
def test_vqf_npz_in_device_units():
    path = data_file("vqf", "imu_data.npz")
    reader = open_log(path)
    assert reader.format == "vqf-npz"
    block = reader.read_all()
    with np.load(path, allow_pickle=False) as oracle:
        np.testing.assert_allclose(block.acc_g * GRAVITY_MPS2, oracle["acc"], rtol=1e-6)
        np.testing.assert_allclose(np.deg2rad(block.gyro_dps), oracle["gyr"], rtol=1e-6)
        rate = float(oracle["sampling_rate"])
    assert reader.header["sampling_rate_hz"] == pytest.approx(rate)
    assert block.time_s[1] == pytest.approx(1 / rate)
    assert abs(rest_acc_norm_g(block) - 1.0) < 0.02
    assert 0.2 < median_field_gauss(block) < 0.7


def test_npz_with_pickled_objects_is_refused_unloaded(tmp_path, monkeypatch):
    path = tmp_path / "evil.npz"
    np.savez(
        path,
        gyr=np.array([{"payload": 1}], dtype=object),
        acc=np.zeros((1, 3)),
        sampling_rate=100.0,
    )
    calls = []
    real_load = np.load
    monkeypatch.setattr(np, "load", lambda *a, **k: calls.append(k) or real_load(*a, **k))
    with pytest.raises(LogFormatError, match="pickle") as info:
        open_log(path)
    assert "gyr" in str(info.value)
    assert all(k.get("allow_pickle") is False for k in calls)


def test_npz_missing_keys_is_refused(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, x=np.zeros(3))
    with pytest.raises(LogFormatError, match="missing gyr"):
        open_log(path)


def test_format_is_detected_from_content_not_extension(tmp_path):
    source = data_file("vqf", "imu_data.npz")
    disguised = tmp_path / "recording.csv"
    shutil.copyfile(source, disguised)
    assert open_log(disguised).format == "vqf-npz"


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(LogFormatError, match="cannot open"):
        open_log(tmp_path / "nope.csv")
    with pytest.raises(LogFormatError, match="folder"):
        open_log(tmp_path)


def test_gzip_compressed_xio_file_is_detected(tmp_path):
    import gzip

    source = data_file("xio-gait", "short_walk.csv")
    path = tmp_path / "walk.gz"
    path.write_bytes(gzip.compress(source.read_bytes()))
    reader = open_log(path)
    assert reader.format == "xio-csv" and len(reader.read_all()) == len(read_log(source))
