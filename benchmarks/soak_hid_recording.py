"""A 30-minute recording through the fake hid device, in simulated time: does it lose any report?

The simulator ("mixed": rest, turns, figure-eight, a walk) feeds the fake 1056, which the real
driver reads through the hidapi transport and the fake hid module, in a reader thread, into a
Recorder (CSV v1 log), as ``imuscope record`` does. Pacing: the fake sends a report every 8 ms
of a :class:`SimulatedClock` shared with the driver (its read deadlines and host arrival times
run on the same clock; sleeping advances it), so 30 minutes of device time take a few tens of
seconds of CPU. 1800 s / 8 ms = 225,000 reports of 2 samples.

Checks: every report the fake delivered after its calibration packet was decoded (no counter
gap, no lost sample), and the log holds every sample, on a 4 ms timeline without a gap.
Run: .venv/bin/python benchmarks/soak_hid_recording.py [--minutes 30] [--transport hidapi|pyusb]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from imuscope.core.devices.usb import open_sim_via_usb
from imuscope.core.devices.usb.fake_device import SimulatedClock
from imuscope.core.logs import open_log
from imuscope.core.session.reader import ReaderThread
from imuscope.core.session.recorder import Recorder


def soak(minutes: float, transport: str, folder: Path) -> dict:
    clock = SimulatedClock()
    device = open_sim_via_usb(
        "hid://" if transport == "hidapi" else "usb://",
        scenario="mixed",
        seed=3,
        duration_s=minutes * 60.0,
        realtime=True,
        transport=transport,
        clock=clock,
    )
    path = folder / f"soak-{transport}.csv"
    recorder = Recorder(
        path, {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056", "source": device.url}
    )
    reader = ReaderThread(device, read_timeout_s=0.1)
    reader.add_listener(recorder)
    wall, cpu, simulated = time.perf_counter(), time.process_time(), clock.monotonic()
    reader.start()
    if not reader.wait_finished(3600.0):
        raise SystemExit("soak: the reader did not finish within an hour of wall time")
    reader.stop()
    recorder.drain()
    wall, cpu, simulated = (
        time.perf_counter() - wall,
        time.process_time() - cpu,
        clock.monotonic() - simulated,
    )
    fake = device.fake
    log = open_log(path).read_all()
    steps = np.diff(log.time_s)
    return {
        "transport": transport,
        "path": path,
        "simulated_s": simulated,
        "wall_s": wall,
        "cpu_s": cpu,
        "reports_made": fake.packets_sent,
        "reports_delivered": fake.reports_delivered,
        "samples_delivered": fake.samples_delivered,
        "decoded_packets": device.counters.packets,
        "samples_read": device.counters.samples,
        "rows_logged": len(log),
        "recorder_rows": recorder.samples_written,
        "lost_samples": device.counters.lost_samples,
        "counter_gaps": device.counters.counter_gaps,
        "bad_packets": device.counters.bad_packets,
        "late_packets": device.counters.late_packets,
        "timeouts": device.counters.timeouts,
        "max_step_s": float(steps.max()),
        "min_step_s": float(steps.min()),
        "reader_error": reader.error,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--minutes", type=float, default=30.0, help="device minutes to record (simulated time)"
    )
    parser.add_argument("--transport", choices=("hidapi", "pyusb"), default="hidapi")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="imuscope-soak-") as folder:
        r = soak(args.minutes, args.transport, Path(folder))
    expected_reports = int(round(args.minutes * 60.0 * 1000.0 / 8.0))
    print(
        f"{args.minutes:g} simulated minutes through the fake hid device ({r['transport']} transport), "
        f"paced at 8 ms on a simulated clock: {r['simulated_s']:.1f} s simulated in {r['wall_s']:.1f} s wall, "
        f"{r['cpu_s']:.1f} s CPU"
    )
    print(
        f"  reports made by the fake:         {r['reports_made']:>9,} (target {expected_reports:,}; "
        f"{r['reports_made'] - r['reports_delivered']} discarded while attaching, before the calibration packet)"
    )
    print(
        f"  reports delivered after calib.:   {r['reports_delivered']:>9,}   decoded by the driver: "
        f"{r['decoded_packets'] - 1:,} (+1 calibration packet)"
    )
    print(
        f"  samples delivered / read / logged: {r['samples_delivered']:,} / {r['samples_read']:,} / "
        f"{r['rows_logged']:,}"
    )
    print(
        f"  lost samples {r['lost_samples']}, counter gaps {r['counter_gaps']}, bad packets {r['bad_packets']}, "
        f"late packets {r['late_packets']}, time-outs {r['timeouts']}; log steps {r['min_step_s'] * 1000:.3f}–"
        f"{r['max_step_s'] * 1000:.3f} ms"
    )
    ok = (
        r["reader_error"] is None
        and r["lost_samples"] == 0
        and r["counter_gaps"] == 0
        and r["bad_packets"] == 0
        and r["decoded_packets"] - 1 == r["reports_delivered"]
        and r["samples_delivered"] == r["samples_read"] == r["rows_logged"] == r["recorder_rows"]
        and abs(r["max_step_s"] - 0.004) < 1e-6
        and abs(r["min_step_s"] - 0.004) < 1e-6
    )
    print(
        "no report lost: OK"
        if ok
        else f"REPORTS LOST or log incomplete (reader error: {r['reader_error']})"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
