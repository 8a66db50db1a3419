"""Reliability across parts: bad readings never crash processing and their flags reach the results;
a replug during a recording continues the session or starts a new file, as the user chose."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.logs import open_log, write_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]


def damaged_walk():
    """A simulated walk with a gyro dropout (NaN), a saturated accelerometer burst and no compass."""
    block = simulate("walk", duration_s=12.0, seed=4)
    block.gyro_dps[600:620] = np.nan
    block.gyro_valid[600:620] = False
    block.acc_g[900:910] = 5.0
    block.acc_valid[900:910] = False
    block.mag_gauss[1200:1500] = np.nan
    block.mag_valid[1200:1500] = False
    return block


def test_bad_readings_are_bridged_and_flagged_not_a_crash():
    block = damaged_walk()
    for engine in ("default", "seed", "fusion"):
        results = process_block(block, engine=engine)
        assert len(results) == len(block)
        for name in ("quat", "lin_acc_mps2", "vel_mps", "pos_m"):
            assert np.all(np.isfinite(getattr(results, name))), f"{engine}: {name} not finite"
        assert np.count_nonzero(results.diagnostics["gyro_bridged"]) == 20, engine
        assert np.count_nonzero(results.diagnostics["acc_bridged"]) == 10, engine


def test_flags_reach_the_results_csv(tmp_path):
    log = tmp_path / "damaged.csv"
    write_log(log, damaged_walk(), {"device": "PhidgetSpatial 3/3/3 1056"})
    out = tmp_path / "results.csv"
    run = subprocess.run(
        [sys.executable, "-m", "app", "process", str(log), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    header = out.read_text().splitlines()[0].split(",")
    assert header[:15] == [
        "time_s",
        "qw",
        "qx",
        "qy",
        "qz",
        "lin_acc_x_mps2",
        "lin_acc_y_mps2",
        "lin_acc_z_mps2",
        "vel_x_mps",
        "vel_y_mps",
        "vel_z_mps",
        "pos_x_m",
        "pos_y_m",
        "pos_z_m",
        "stationary",
    ]
    table = np.genfromtxt(out, delimiter=",", names=True)
    assert table.shape[0] == 3000
    assert int(table["gyro_bridged"].sum()) == 20 and int(table["acc_bridged"].sum()) == 10
    assert np.all(np.isfinite(table["pos_x_m"]))


@pytest.mark.parametrize("new_file", [False, True])
def test_replug_mid_recording_continues_or_starts_a_new_file(tmp_path, new_file):
    from imuscope.core.devices.usb.driver import Phidget1056Device
    from imuscope.core.devices.usb.fake_backend import Fake1056Backend
    from imuscope.core.devices.usb.fake_device import FakeUsbDevice, block_source
    from imuscope.core.session.reader import ReaderThread
    from imuscope.core.session.recorder import Recorder

    fake = FakeUsbDevice(block_source(simulate("figure8", duration_s=8.0, seed=2)))
    device = Phidget1056Device("usb://", backend=Fake1056Backend([fake]), replug_poll_s=0.02)
    path = tmp_path / "session.csv"
    recorder = Recorder(
        path, {"device": "PhidgetSpatial 3/3/3 1056"}, new_file_on_reconnect=new_file
    )

    class CableYanker:
        samples = 0
        yanked = False

        def on_block(self, block):
            self.samples += len(block)
            if self.samples >= 400 and not self.yanked:
                self.yanked = True
                fake.schedule("unplug")

        def on_event(self, event):
            if event.kind == "disconnected":
                fake.replug(counter_start_ms=0)  # the counter restarts at 0 on a new attach

    reader = ReaderThread(device)
    reader.add_listener(recorder)
    reader.add_listener(CableYanker())
    reader.start()
    # a real 1056 streams forever: stop once the fake has served its whole simulated run
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not (
        fake.source_exhausted and recorder.samples_received == len(fake.delivered_samples())
    ):
        time.sleep(0.05)
    reader.stop()
    recorder.close()
    assert reader.error is None and recorder.error is None
    kinds = [e.kind for e in reader.events]
    assert "disconnected" in kinds and "reconnected" in kinds
    assert recorder.paths == ([path, tmp_path / "session-2.csv"] if new_file else [path])
    blocks = [open_log(p).read_all() for p in recorder.paths]
    times = np.concatenate([b.time_s for b in blocks])
    assert np.all(np.diff(times) > 0), "the timeline went backwards across the replug"
    assert sum(len(b) for b in blocks) == len(fake.delivered_samples()) == recorder.samples_written
    if new_file:
        assert all(len(b) > 100 for b in blocks)


# --- bounded memory and time (issue 20 §5) ---------------------------------------------------
def _repetitive_gzip_log(path, rows: int) -> int:
    """A .csv.gz of ``rows`` identical still rows: compresses ~500×, as a gzip bomb does."""
    import gzip

    head = (
        "# imuscope log v1\n# device: PhidgetSpatial 3/3/3 1056\ntime_s,acc_x_g,acc_y_g,acc_z_g,gyro_x_dps,"
        "gyro_y_dps,gyro_z_dps,mag_x_gauss,mag_y_gauss,mag_z_gauss,flags\n"
    )
    with gzip.open(path, "wt", compresslevel=9) as out:
        out.write(head)
        for start in range(0, rows, 10000):
            out.write(
                "".join(
                    f"{i * 0.004:.3f},0,0,1,0,0,0,0.2,0,-0.4,\n"
                    for i in range(start, min(rows, start + 10000))
                )
            )
    return path.stat().st_size


@pytest.mark.parametrize("command", ["info", "process", "score"])
def test_a_compressed_log_bigger_than_memory_is_read_up_to_the_cap_and_says_so(
    tmp_path, monkeypatch, command
):
    """IMUSCOPE_MAX_SAMPLES stands in for the machine's memory: 300,000 rows in ~0.5 MB against a
    cap of 20,000 samples, as a 5 MB .csv.gz against the 2 GB a machine can hold."""
    log = tmp_path / "bomb.csv.gz"
    size = _repetitive_gzip_log(log, 300_000)
    assert size < 1_000_000
    monkeypatch.setenv("IMUSCOPE_MAX_SAMPLES", "20000")
    argv = {
        "info": [str(log), "--json"],
        "process": [str(log), "--out", str(tmp_path / "r.csv")],
        "score": [str(log), "--engines", "seed"],
    }[command]
    run = subprocess.run(
        [sys.executable, "-m", "app", command, *argv],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert run.returncode == 0, run.stderr
    said = (
        json.dumps(json.loads(run.stdout)["logs"][0]["warnings"])
        if command == "info"
        else run.stderr
    )
    assert f"{log}: read stopped after 20,000 samples (79.996 s)" in said
    if command == "process":
        assert (tmp_path / "r.csv").read_text().count("\n") == 20001
    if command == "info":
        assert json.loads(run.stdout)["logs"][0]["samples"] == 20000


def test_a_fifo_in_a_folder_is_named_and_skipped_not_waited_on(tmp_path):
    write_log(tmp_path / "walk.csv", simulate("walk", duration_s=4.0, seed=1), {"device": "sim"})
    os.mkfifo(tmp_path / "pipe.csv")
    for command in (
        ["score", str(tmp_path), "--engines", "seed"],
        ["process", str(tmp_path), "--out", str(tmp_path / "out")],
        ["info", str(tmp_path / "pipe.csv")],
    ):
        run = subprocess.run(
            [sys.executable, "-m", "app", *command],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert "pipe.csv: " in run.stderr and "FIFO" in run.stderr, run.stderr
    assert (tmp_path / "out" / "walk-results.csv").exists()


def test_reads_are_capped_in_bytes_read_not_by_the_size_the_file_claims(tmp_path):
    from imuscope.core.errors import LogFormatError
    from imuscope.core.files.inputs import read_capped

    with pytest.raises(LogFormatError, match="is a character device"):
        read_capped("/dev/zero", 1000)
    (tmp_path / "zero.json").symlink_to("/dev/zero")
    with pytest.raises(LogFormatError, match=r"zero\.json: is a character device"):
        read_capped(tmp_path / "zero.json", 1000)
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 1001)
    with pytest.raises(LogFormatError, match="more than 1,000 bytes"):
        read_capped(big, 1000)
    assert read_capped(big, 1001) == b" " * 1001


# --- readings no sensor can make (issue 20 §6) -----------------------------------------------
def test_impossible_readings_are_missing_like_nan_and_the_results_stay_sane(tmp_path):
    block = simulate("walk", duration_s=12.0, seed=4)
    already = {
        s: int(np.count_nonzero(~getattr(block, f"{s}_valid"))) for s in ("acc", "gyro", "mag")
    }  # dropouts
    block.acc_g[900:905, 0] = 1e308
    block.gyro_dps[100:103, 2] = -1e300
    block.mag_gauss[2000:2010] = 7e200
    log = tmp_path / "impossible.csv"
    write_log(log, block, {"device": "PhidgetSpatial 3/3/3 1056"})
    reader = open_log(log)
    read = reader.read_all()
    added = {s: int(np.count_nonzero(~getattr(read, f"{s}_valid"))) - already[s] for s in already}
    assert added == {"acc": 5, "gyro": 3, "mag": 10}
    assert any("beyond the sensor's range" in w and "(38 " in w for w in reader.warnings), (
        reader.warnings
    )
    out = tmp_path / "results.csv"
    run = subprocess.run(
        [sys.executable, "-m", "app", "process", str(log), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0 and "beyond the sensor's range" in run.stderr, run.stderr
    rows = out.read_text().splitlines()
    cells = [cell for row in rows[1:] for cell in row.split(",")]
    assert "" not in cells and max(len(cell) for cell in cells) <= 16  # no empty, no 300-digit cell
    table = np.genfromtxt(out, delimiter=",", names=True)
    assert np.all(np.isfinite(table.view((float, len(table.dtype.names)))))
    assert (
        int(table["acc_bridged"].sum()) == 5 + already["acc"]
        and int(table["gyro_bridged"].sum()) == 3 + already["gyro"]
    )
    assert np.abs(table["pos_x_m"]).max() < 100


def test_the_limits_are_the_named_sensors(tmp_path):
    """9 g is past what a 1056 can report (it clamps at 5.1 g) but within another IMU's range."""
    block = simulate("walk", duration_s=3.0, seed=4)
    block.acc_g[100:102, 2] = 9.0
    for device, invalid in (("PhidgetSpatial 3/3/3 1056", 2), ("NGIMU", 0)):
        write_log(tmp_path / "log.csv", block, {"device": device})
        assert (
            int(np.count_nonzero(~open_log(tmp_path / "log.csv").read_all().acc_valid)) == invalid
        ), device
