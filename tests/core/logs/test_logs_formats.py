"""Other tools' recordings read with the right units, time base and reference (fixtures written
as each tool writes them: tests/tests.support.formats.py), and a multi-file export is one recording."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import detect_format, open_log
from tests.support.formats import (
    G,
    Motion,
    asl_files,
    instants,
    ngimu_files,
    phyphox_files,
    repoimu_text,
    sensor_logger_files,
    write_files,
    write_rosbag,
    xsens_text,
    ximu3_files,
)

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def motion():
    return Motion()


def assert_follows(block, motion, first_gyro_s, mag=True, acc_tolerance_g=0.01):
    """Every sensor of ``block`` matches the motion at the block's instants (time 0 = the first
    gyroscope reading at ``first_gyro_s``), in the 1056's units; no reading invented."""
    t = block.time_s + first_gyro_s
    assert np.all(np.diff(block.time_s) > 0)
    np.testing.assert_allclose(block.gyro_dps, np.degrees(motion.gyro_radps(t)), atol=0.02)
    acc = block.acc_valid
    assert acc.mean() > 0.97
    np.testing.assert_allclose(block.acc_g[acc], motion.acc_mps2(t[acc]) / G, atol=acc_tolerance_g)
    assert np.all(np.isnan(block.acc_g[~acc]))  # missing, never zeros
    if mag:
        ok = block.mag_valid
        assert ok.mean() > 0.95
        np.testing.assert_allclose(block.mag_gauss[ok], motion.mag_ut(t[ok]) / 100.0, atol=0.004)


def test_euroc_folder_file_and_zip_with_reference(tmp_path, motion):
    folder = write_files(tmp_path / "MH_01", asl_files(motion))
    zipped = write_files(tmp_path / "MH_01.zip", asl_files(motion), as_zip=True, top="MH_01")
    imu_file = folder / "mav0" / "imu0" / "data.csv"
    assert detect_format(imu_file) == "asl-csv"
    assert detect_format(folder) == detect_format(zipped) == "asl"
    for given in (folder, folder / "mav0", imu_file, zipped):
        reader = open_log(given)
        block = reader.read_all()
        assert_follows(block, motion, 0.0, mag=False)
        assert 1e3 * np.median(np.diff(block.time_s)) == pytest.approx(
            5.0, abs=1e-3
        )  # 200 Hz, ns time stamps
        assert block.has_truth, given
        known = np.isfinite(block.true_quat).all(axis=1)
        assert known.mean() > 0.99
        q_ref = motion.quat_wxyz(block.time_s[known])
        dots = np.abs(np.sum(block.true_quat[known] * q_ref, axis=1))
        assert (
            dots.min() > 0.99999
        )  # q_RS is sensor→reference, w first, interpolated at the IMU's instants
        assert reader.warnings == [], reader.warnings


def test_euroc_without_reference(tmp_path, motion):
    folder = write_files(tmp_path / "seq", asl_files(motion, with_truth=False))
    block = open_log(folder).read_all()
    assert not block.has_truth


@pytest.mark.parametrize("as_zip", [False, True])
def test_sensor_logger_android_export_uses_total_acceleration(tmp_path, motion, as_zip):
    target = tmp_path / ("rec.zip" if as_zip else "rec")
    write_files(
        target, sensor_logger_files(motion), as_zip=as_zip, top="rec_2023" if as_zip else None
    )
    reader = open_log(target)
    assert reader.format == "sensor-logger"
    block = reader.read_all()
    gyro_t = instants(100.0, 0.0, 0.0004, 1)
    assert len(block) == len(gyro_t)  # the gyroscope's instants: no row per other sensor
    assert_follows(block, motion, gyro_t[0])
    assert reader.header["files_used"]["accelerometer"] == "TotalAcceleration.csv"
    assert {"device_qw", "device_qx"} <= set(block.extra)
    assert reader.warnings == [], reader.warnings


def test_sensor_logger_ios_export_adds_gravity_and_turns_the_sign(tmp_path, motion):
    folder = write_files(tmp_path / "ios", sensor_logger_files(motion, platform="ios"))
    reader = open_log(folder / "Gyroscope.csv")  # one file of the export: the export is read
    block = reader.read_all()
    assert_follows(block, motion, instants(100.0, 0.0, 0.0004, 1)[0])
    assert reader.header["platform"] == "ios"
    assert reader.header["files_used"]["accelerometer"] == "Accelerometer.csv + Gravity.csv"


def test_sensor_logger_accelerometer_alone_is_named_gravity_removed(tmp_path, motion):
    files = sensor_logger_files(motion, total=False)
    del files["Gravity.csv"]
    folder = write_files(tmp_path / "no_gravity", files)
    reader = open_log(folder)
    assert reader.header["acc_gravity_removed"] is True
    assert any(w.split(": ", 1)[1].startswith("gravity removed") for w in reader.warnings), (
        reader.warnings
    )
    out = tmp_path / "out.csv"
    run = subprocess.run(
        [sys.executable, "-m", "app", "process", str(folder), "--out", str(out)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 2 and "gravity removed" in run.stderr and not out.exists()


@pytest.mark.parametrize("semicolon", [False, True])
def test_phyphox_export(tmp_path, motion, semicolon):
    target = write_files(
        tmp_path / "phyphox.zip", phyphox_files(motion, semicolon=semicolon), as_zip=True
    )
    reader = open_log(target)
    assert reader.format == "phyphox"
    assert_follows(reader.read_all(), motion, 0.0012)
    assert reader.warnings == []


def test_phyphox_linear_acceleration_is_caught(tmp_path, motion):
    folder = write_files(tmp_path / "linear", phyphox_files(motion, linear=True))
    reader = open_log(folder)
    assert reader.header.get("acc_gravity_removed")
    assert any("gravity removed" in w for w in reader.warnings)


def test_phyphox_single_table_of_one_sensor(tmp_path, motion):
    path = tmp_path / "Raw Data.csv"
    path.write_text(phyphox_files(motion)["Gyroscope.csv"], encoding="utf-8")
    assert detect_format(path) == "phyphox"
    block = open_log(path).read_all()
    assert block.has_sensor("gyro") and not block.has_sensor("acc")


def test_ximu3_gui_export_folder(tmp_path, motion):
    folder = write_files(tmp_path / "Logged Data", ximu3_files(motion))
    reader = open_log(folder)
    assert reader.format == "ximu3-export"
    block = reader.read_all()
    assert_follows(block, motion, 0.0)
    assert {"onboard_qw", "high_g_acc_x_g"} <= set(block.extra)
    assert reader.warnings == []


def test_ngimu_sensors_and_quaternion(tmp_path, motion):
    folder = write_files(tmp_path / "NGIMU - 0035", ngimu_files(motion))
    reader = open_log(folder)
    assert reader.format == "ngimu-export"
    block = reader.read_all()
    assert_follows(block, motion, 0.0)
    known = np.isfinite(block.extra["onboard_qw"])
    assert known.mean() > 0.95


def test_xsens_mt_manager_export(tmp_path, motion):
    path = tmp_path / "MT_012005D6_000-000.txt"
    path.write_text(xsens_text(motion))
    assert detect_format(path) == "xsens-txt"
    reader = open_log(path)
    block = reader.read_all()
    assert 1e3 * np.median(np.diff(block.time_s)) == pytest.approx(
        10.0, abs=1e-6
    )  # the 10 kHz counter wrapped
    assert_follows(block, motion, 0.0)
    assert reader.warnings == []


def test_repoimu_trial_with_vicon_reference(tmp_path, motion):
    path = tmp_path / "TStick_Test02_Trial1.csv"
    path.write_text(repoimu_text(motion))
    assert detect_format(path) == "repoimu-csv"
    block = open_log(path).read_all()
    assert_follows(block, motion, 0.01)
    assert block.has_truth
    hidden = ~np.isfinite(block.true_quat).all(axis=1)
    assert (
        35 <= np.count_nonzero(hidden) <= 45
    )  # the rows where Vicon saw no markers: missing, not zeros


@pytest.mark.parametrize("version,storage", [(1, None), (2, "sqlite3"), (2, "mcap")])
def test_ros_bags(tmp_path, motion, version, storage):
    pytest.importorskip("rosbags")
    bag = write_rosbag(
        tmp_path / ("imu.bag" if version == 1 else "imu_bag"), motion, version, storage or "sqlite3"
    )
    inner = (
        next(bag.glob("*.db3"), None) or next(bag.glob("*.mcap"), None) if bag.is_dir() else None
    )
    for given in [bag] + ([inner] if inner else []):
        assert detect_format(given) == "rosbag"
        reader = open_log(given)
        block = reader.read_all()
        assert (
            reader.header["imu_topic"] == "/imu/data"
            and reader.header["magnetic_field_topic"] == "/imu/mag"
        )
        assert_follows(block, motion, 0.0)
        assert "onboard_qw" in block.extra


def test_ros_bag_reader_says_which_extra_to_install(tmp_path, monkeypatch):
    path = tmp_path / "x.bag"
    path.write_bytes(b"#ROSBAG V2.0\n" + b"\0" * 64)
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)  # as if rosbags were not installed
    with pytest.raises(LogFormatError, match=r"imuscope\[ros\]"):
        open_log(path)


def test_matlab_file_that_is_not_broad_lists_its_variables(tmp_path):
    import h5py
    import scipy.io

    mat = tmp_path / "phone.mat"
    scipy.io.savemat(mat, {"gyroBuffer": np.zeros((4, 10528)), "fs": 100.0})
    with pytest.raises(LogFormatError, match=r"found: gyroBuffer 4×10528 double, fs 1×1 double"):
        open_log(mat)
    h5 = tmp_path / "phone.h5"
    with h5py.File(h5, "w") as handle:
        handle["gyroBuffer"] = np.zeros((10528, 4))
    with pytest.raises(LogFormatError, match=r"found: gyroBuffer 4×10528 float64"):
        open_log(h5)


def test_zip_that_is_no_export_names_what_it_holds(tmp_path):
    import zipfile

    path = tmp_path / "photos.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("a.jpg", b"\xff\xd8")
    with pytest.raises(LogFormatError, match="holds a.jpg"):
        open_log(path)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "app", *map(str, args)], capture_output=True, text=True, cwd=ROOT
    )


def test_an_export_is_one_recording_for_every_command(tmp_path, motion):
    folder = write_files(tmp_path / "phone", sensor_logger_files(motion))
    info = _cli("info", folder, "--json")
    assert info.returncode == 0, info.stderr
    logs = json.loads(info.stdout)["logs"]
    assert len(logs) == 1 and logs[0]["format"] == "sensor-logger"
    out = tmp_path / "results.csv"
    run = _cli("process", folder, "--out", out, "--json")
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    assert summary["rows"] == len(instants(100.0, 0.0, 0.0004, 1)) and summary["warnings"] == []
    converted = tmp_path / "phone-v1.csv"
    assert _cli("convert", folder, converted).returncode == 0
    assert open_log(converted).read_all().has_sensor("mag")
    score = _cli("score", folder, "--json")
    assert score.returncode == 0, score.stderr
    assert len(json.loads(score.stdout)["logs"]) == 1


def test_folder_runs_name_each_skipped_file_and_take_exports_whole(tmp_path, motion):
    data = tmp_path / "data"
    write_files(data / "phone", sensor_logger_files(motion))
    write_files(data / "euroc", asl_files(motion))
    (data / "README.md").write_text("# my recordings\n")
    (data / "notes.csv").write_text("a,b\n1,2\n")
    out = tmp_path / "out"
    run = _cli("process", data, "--out", out)
    assert run.returncode == 0, run.stderr
    assert "2 of 2 logs processed" in run.stderr
    assert "skipped README.md: unknown log format" in run.stderr
    assert "skipped notes.csv: unknown log format (first line 'a,b')" in run.stderr
    assert sorted(p.name for p in out.iterdir()) == ["euroc-results.csv", "phone-results.csv"]


def test_an_export_of_two_x_imu3_devices_is_two_recordings(tmp_path, motion):
    files = ximu3_files(motion)
    both = {**files, **{name.replace("65577B49", "0A1B2C3D"): text for name, text in files.items()}}
    folder = write_files(tmp_path / "Logged Data", both)
    from imuscope.core.logs.folders import scan_folder

    logs, skipped, _ = scan_folder(folder)
    assert [Path(log).name for log in logs] == [
        "x-IMU3 (0A1B2C3D)",
        "x-IMU3 (65577B49)",
    ] and skipped == []
    with pytest.raises(LogFormatError, match="no known multi-file export"):
        open_log(folder)
