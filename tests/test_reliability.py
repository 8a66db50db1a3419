"""Reliability across parts: bad readings never crash processing and their flags reach the results;
a replug during a recording continues the session or starts a new file, as the user chose."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from core.logs import open_log, write_log
from core.pipeline import process_block
from core.simulator import simulate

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
    run = subprocess.run([sys.executable, "-m", "app", "process", str(log), "--out", str(out)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    header = out.read_text().splitlines()[0].split(",")
    assert header[:15] == ["time_s", "qw", "qx", "qy", "qz", "lin_acc_x_mps2", "lin_acc_y_mps2", "lin_acc_z_mps2",
                           "vel_x_mps", "vel_y_mps", "vel_z_mps", "pos_x_m", "pos_y_m", "pos_z_m", "stationary"]
    table = np.genfromtxt(out, delimiter=",", names=True)
    assert table.shape[0] == 3000
    assert int(table["gyro_bridged"].sum()) == 20 and int(table["acc_bridged"].sum()) == 10
    assert np.all(np.isfinite(table["pos_x_m"]))


@pytest.mark.parametrize("new_file", [False, True])
def test_replug_mid_recording_continues_or_starts_a_new_file(tmp_path, new_file):
    from core.devices.usb.driver import Phidget1056Device
    from core.devices.usb.fake_backend import Fake1056Backend, FakeUsbDevice, block_source
    from core.reader import ReaderThread
    from core.recorder import Recorder

    fake = FakeUsbDevice(block_source(simulate("figure8", duration_s=8.0, seed=2)))
    device = Phidget1056Device("usb://", backend=Fake1056Backend([fake]), replug_poll_s=0.02)
    path = tmp_path / "session.csv"
    recorder = Recorder(path, {"device": "PhidgetSpatial 3/3/3 1056"}, new_file_on_reconnect=new_file)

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
    while time.monotonic() < deadline and not (fake.source_exhausted and
                                               recorder.samples_received == len(fake.delivered_samples())):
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
