"""Recording: the CSV v1 log a recording writes, its header, crash safety and a failing disk."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.devices import open_device
from imuscope.core.logs import open_log
from imuscope.core.session.reader import run_for
from imuscope.core.session.recorder import Recorder, log_header
from imuscope.core.session.ringbuffer import SampleRing
from imuscope.core.simulator import simulate

ROOT = Path(__file__).resolve().parents[3]


def test_record_command_writes_a_valid_log_with_the_header(tmp_path):
    out = tmp_path / "walk.csv"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            str(out),
            "--seconds",
            "4",
            "--device",
            "sim",
            "--interval-ms",
            "10",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    log = open_log(out)
    block = log.read_all()
    assert log.format == "csv-v1"
    assert len(block) == 400 and block.time_s[-1] == pytest.approx(4.0)
    for key in ("device", "serial", "firmware", "data_interval_ms", "calibration", "app_version"):
        assert key in log.header, key
    assert log.header["data_interval_ms"] == 10
    # the recording holds what the simulator produced (to the format's precision)
    expected = simulate("mixed", duration_s=4.0, sample_interval_ms=10.0)
    np.testing.assert_allclose(block.acc_g, expected.acc_g, atol=2e-6)
    np.testing.assert_array_equal(block.mag_valid, expected.mag_valid)


@pytest.mark.parametrize(
    "url", ["sim://?scenario=calibration-tumble", "sim://?scenario=rest&usb=1"]
)
def test_record_seconds_is_device_time_for_a_device_url_too(tmp_path, url):
    # a URL as `imuscope devices` lists it, with no duration: the simulator runs ~100x faster than
    # real time and never ends by itself (this recorded 3 GB in 14 minutes for --seconds 60)
    out = tmp_path / "tumble.csv"
    result = subprocess.run(
        [sys.executable, "-m", "app", "record", str(out), "--seconds", "3", "--device", url],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    block = open_log(out).read_all()
    assert len(block) == 750  # 3 s at 4 ms
    assert block.time_s[-1] - block.time_s[0] == pytest.approx(3.0 - 0.004)


def test_record_makes_the_folders_it_needs_and_says_plainly_when_it_cannot_write(tmp_path):
    def record(out):
        return subprocess.run(
            [sys.executable, "-m", "app", "record", str(out), "--seconds", "1", "--device", "sim"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )

    nested = tmp_path / "2026" / "december" / "rest.csv"
    assert record(nested).returncode == 0 and len(open_log(nested).read_all()) == 250
    in_the_way = tmp_path / "notes.txt"
    in_the_way.write_text("a file, not a folder\n")
    a_folder = tmp_path / "already-a-folder.csv"
    a_folder.mkdir()  # the log's name is taken by a folder: it cannot be opened as a file
    for out in (in_the_way / "log.csv", a_folder):
        result = record(out)
        assert result.returncode == 2, result.stderr
        assert "Traceback" not in result.stderr and str(out) in result.stderr
    assert in_the_way.read_text() == "a file, not a folder\n"  # nothing clobbered


def test_device_time_limit_cuts_the_block_that_crosses_it():
    from imuscope.core.session.reader import DeviceTimeLimit

    class Collect:
        def __init__(self):
            self.blocks, self.stopped = [], False

        def on_block(self, block):
            self.blocks.append(block)

        def on_stop(self):
            self.stopped = True

    block = simulate("rest", duration_s=2.0, seed=0)  # 0.004 … 2.000 s
    sink = Collect()
    limit = DeviceTimeLimit(sink, 1.0)
    limit.on_block(block[:100])
    assert not limit.done.is_set()
    limit.on_block(block[100:])
    limit.on_block(block)  # after the limit: nothing more
    limit.on_stop()
    assert limit.done.is_set() and sink.stopped
    times = np.concatenate([b.time_s for b in sink.blocks])
    assert (
        len(times) == 250 and times[0] == pytest.approx(0.004) and times[-1] == pytest.approx(1.0)
    )


def test_gzip_recording_reads_back(tmp_path):
    out = tmp_path / "rest.csv.gz"
    recorder = Recorder(out, log_header({"serial": "X"}))
    run_for(open_device("sim://?scenario=rest&duration_s=3"), 30, [recorder])
    assert open_log(out).read_all().time_s[-1] == pytest.approx(3.0)


def test_sigkill_mid_recording_loses_at_most_the_last_second(tmp_path):
    out = tmp_path / "killed.csv"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            str(out),
            "--seconds",
            "60",
            "--device",
            "sim",
            "--realtime",
            "--scenario",
            "rest",
        ],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        # wait for the first flushed samples, then note device time against wall time
        deadline = time.monotonic() + 30
        first_seen = None
        while time.monotonic() < deadline:
            if out.exists() and out.stat().st_size > 4000:
                try:
                    first_seen = (time.monotonic(), open_log(out).read_all().time_s[-1])
                    break
                except Exception:
                    pass
            time.sleep(0.05)
        assert first_seen is not None, "the recording never flushed"
        time.sleep(2.5)
        killed_at = time.monotonic()
        process.send_signal(signal.SIGKILL)
        process.wait(10)
    finally:
        if process.poll() is None:
            process.kill()
    log = open_log(out)
    block = log.read_all()
    device_time_at_kill = first_seen[1] + (killed_at - first_seen[0])
    assert block.time_s[-1] >= device_time_at_kill - 1.0, (block.time_s[-1], device_time_at_kill)
    assert np.all(np.diff(block.time_s) > 0)


def test_full_disk_stops_recording_with_a_message_and_the_live_view_continues():
    recorder = Recorder("/dev/full", log_header({}), flush_interval_s=0.0)
    ring = SampleRing(100_000)
    reader = run_for(open_device("sim://?scenario=rest&duration_s=5"), 30, [recorder, ring])
    assert reader.error is None
    assert ring.total_samples == 1250  # the live path kept every sample
    assert recorder.error and "/dev/full" in recorder.error and "No space left" in recorder.error
    assert not recorder.recording


def test_file_becoming_unwritable_keeps_what_was_written(tmp_path):
    out = tmp_path / "yanked.csv"
    recorder = Recorder(out, log_header({}), flush_interval_s=0.0)
    sim = open_device("sim://?scenario=rest&duration_s=20&block_ms=100").open()
    for _ in range(20):
        recorder.on_block(sim.read())
    assert recorder.drain()
    written = recorder.samples_written
    os.close(recorder._writer._file.fileno())  # the disk goes away under the open file
    for _ in range(5):
        recorder.on_block(sim.read())
    assert recorder.drain()
    sim.close()
    recorder.close()
    assert recorder.error and "recording stopped" in recorder.error
    block = open_log(out).read_all()
    assert written - 50 <= len(block) <= written  # every flushed sample, as whole lines
    np.testing.assert_allclose(np.diff(block.time_s), 0.004, atol=1e-9)


@pytest.mark.parametrize("usb", [False, True])
def test_the_device_profile_is_applied_on_attach_and_written_in_the_header(
    tmp_path, config_dir, usb
):
    from imuscope.core.calibration.profiles import load_profile, save_profile

    profile = load_profile("SIM-1056")
    profile.set_compass(
        {"offset_gauss": [0.05, -0.02, 0.08], "matrix": np.eye(3).tolist(), "field_gauss": 0.49}
    )
    profile.set_gyro({"offsets_dps": [0.05, -0.05, 0.05]})
    save_profile(profile)
    out = tmp_path / "with-profile.csv"
    url = "sim://?scenario=rest&duration_s=2&block_ms=500" + ("&usb=1" if usb else "")
    run = subprocess.run(
        [sys.executable, "-m", "app", "record", str(out), "--seconds", "2", "--device", url],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "IMUSCOPE_CONFIG_DIR": str(config_dir)},
    )
    assert run.returncode == 0, run.stderr
    log = open_log(out)
    header = log.header["profile"]
    assert header["serial"] == "SIM-1056"
    # the device (the driver, or the simulator like it) corrects on the host: the log says so and
    # carries no second correction for processing to apply
    assert header["applied_on_device"] == ["compass correction", "gyro offsets"]
    assert "compass" not in header and "gyro_offsets_dps" not in header
    assert log.header["calibration"]["host"]["gyro_offsets_dps"] == [0.05, -0.05, 0.05]
    # and the samples are corrected: the simulated bias minus the profile's offsets remains
    from imuscope.core.simulator import Simulator

    bias = Simulator("rest", seed=0).errors.gyro_bias_dps
    np.testing.assert_allclose(
        log.read_all().gyro_dps.mean(axis=0), bias - [0.05, -0.05, 0.05], atol=0.02
    )
