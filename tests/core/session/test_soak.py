"""Long runs stay bounded: one hour of a 250 Hz simulated 1056 through the whole live path.

Accelerated (the simulator runs as fast as it can), through the reader thread, the recorder, the
GUI's ring buffer and the live pipeline the GUI runs. Proves: no sample dropped or duplicated,
timestamps monotonic across the 16-bit counter's wraps, memory growth bounded (printed).
"""

import gc

import numpy as np
import psutil

from imuscope.core.devices import open_device
from imuscope.core.logs import open_log
from imuscope.core.motion.pipeline import LivePipeline
from imuscope.core.session.reader import run_for
from imuscope.core.session.recorder import Recorder, log_header
from imuscope.core.session.ringbuffer import SampleRing

HOUR_S = 3600.0
RATE_HZ = 250


class TimelineCheck:
    """Listener: counts samples, checks the timeline, runs the live pipeline on every block."""

    def __init__(self):
        self.samples = 0
        self.last_time = -np.inf
        self.backwards = 0
        self.pipeline = LivePipeline(engine="default", zupt=True)
        self.results = 0
        self.memory_mb = []  # resident memory after each simulated minute
        self.process = psutil.Process()

    def on_block(self, block):
        if block.time_s[0] <= self.last_time or np.any(np.diff(block.time_s) <= 0):
            self.backwards += 1
        self.last_time = block.time_s[-1]
        before = self.samples // (RATE_HZ * 60)
        self.samples += len(block)
        self.results += len(self.pipeline.process(block))
        if self.samples // (RATE_HZ * 60) != before:
            self.memory_mb.append(self.process.memory_info().rss / 1e6)


def test_one_hour_at_250_hz_drops_nothing_and_stays_bounded(tmp_path):
    gc.collect()
    rss_before = psutil.Process().memory_info().rss
    check = TimelineCheck()
    ring = SampleRing(RATE_HZ * 60)
    recorder = Recorder(tmp_path / "hour.csv", log_header({"serial": "SOAK"}))
    device = open_device(f"sim://?scenario=mixed&duration_s={HOUR_S}&block_ms=500")
    reader = run_for(device, None, [recorder, ring, check])
    recorder.close()
    rss_growth_mb = (psutil.Process().memory_info().rss - rss_before) / 1e6

    expected = int(HOUR_S * RATE_HZ)
    assert reader.error is None and recorder.error is None
    assert check.samples == expected and recorder.samples_written == expected
    assert check.backwards == 0
    assert (
        check.last_time == np.float64(HOUR_S) or abs(check.last_time - HOUR_S) < 1e-6
    )  # 54 counter wraps crossed
    assert (
        check.results >= expected - 64
    )  # the live pipeline kept up (a few samples held for its window)
    assert ring.total_samples == expected and len(ring.latest()) == RATE_HZ * 60

    # Memory: resident size after minute 5 and after minute 60 differ by little (no per-sample
    # growth; an hour of samples kept by mistake would be > 100 MB).
    rss = np.array(check.memory_mb)
    growth = rss[-1] - rss[4]
    print(
        f"\nsoak: {expected} samples, RSS {rss[4]:.1f} → {rss[-1]:.1f} MB from simulated minute 5 to 60, "
        f"{rss_growth_mb:.1f} MB over the whole run"
    )
    assert growth < 30.0, f"resident memory grew {growth:.1f} MB from minute 5 to 60"

    log = open_log(tmp_path / "hour.csv")
    times = np.concatenate([b.time_s for b in log.iter_blocks(200_000)])
    assert times.size == expected and np.all(np.diff(times) > 0)
