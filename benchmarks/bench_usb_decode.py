"""Decode throughput of the 1056 packet decoder, the CPU share it needs for the live 250 samples/s,
and the decode cost on the hidapi path against the pyusb path, in the same run.

Packets are made by the fake device's encoder (2 samples each, as the 1056 sends them, with
compass dropouts) and decoded as the driver does: one decoder call per batch of packets the
driver collects in one read (~16 ms: 2 packets) — the worst realistic case — and in large batches.

Transport paths: each report starts as what the library hands the driver — pyusb's
``array('B')``, cython-hidapi's list of ints — and goes through that transport's
``read_report`` (the real Connection classes, on a stand-in for the library's read that returns
ready-made reports, so no USB and no fake device cost is timed), then the decoder, 2 reports a
call. The two paths are timed alternately, best of several rounds each; the figure is their ratio.
Run: .venv/bin/python benchmarks/bench_usb_decode.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import array
import itertools
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from imuscope.core.devices.usb.calibration_packet import typical_calibration  # noqa: E402
from imuscope.core.devices.usb.packets import Converter, StreamDecoder, build_data_packet  # noqa: E402

LIVE_SAMPLES_PER_S = 250.0
TARGET_CPU_PCT = 2.0
TARGET_HID_OVER_USB = 1.10  # the hidapi path may cost at most 10 % more than the pyusb path


def make_packets(seconds: float, seed: int = 0):
    calibration = typical_calibration(seed)
    converter = Converter(calibration)
    rng = np.random.default_rng(seed)
    n = int(seconds * LIVE_SAMPLES_PER_S) // 2 * 2
    acc = np.array([0.0, 0.0, 1.0]) + rng.normal(0, 0.05, (n, 3))
    gyro = rng.normal(0, 30.0, (n, 3))
    mag = np.array([0.2, 0.0, -0.45]) + rng.normal(0, 0.01, (n, 3))
    mag[rng.random(n) < 0.028] = np.nan  # ~7 dropouts per second
    raw = converter.to_counts(acc, gyro, mag)
    valid = np.all(np.isfinite(mag), axis=1)
    packets = [build_data_packet(4 * k, raw[k : k + 2], valid[k : k + 2]) for k in range(0, n, 2)]
    return calibration, packets, n


def measure(calibration, packets, n_samples, batch: int, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        decoder = StreamDecoder(calibration)
        start = time.process_time()
        for at in range(0, len(packets), batch):
            chunk = packets[at : at + batch]
            decoder.feed_many(chunk, [0.0] * len(chunk))
        best = min(best, time.process_time() - start)
    return n_samples / best


class _LibraryReads:
    """Stands in for the library's read: returns the next ready-made report (in its own type)."""

    def __init__(self, reports):
        self._next = itertools.cycle(reports).__next__

    def read(self, *args, **kwargs):
        return self._next()


def transport_connections(packets):
    """(name, Connection) for pyusb and hidapi, reading ``packets`` as their libraries return them."""
    from imuscope.core.devices.usb.hid import ReportLengths
    from imuscope.core.devices.usb.hidapi_transport import HidapiConnection
    from imuscope.core.devices.usb.pyusb_transport import PyUsbConnection

    pyusb = PyUsbConnection(
        _LibraryReads([array.array("B", p) for p in packets]), ReportLengths(61, 8), "1", "bench"
    )
    hidapi = HidapiConnection(
        None, _LibraryReads([list(p) for p in packets]), b"bench", "1", "bench"
    )
    return [
        ("pyusb  (array('B') -> bytes -> decode)", pyusb),
        ("hidapi (list[int] -> bytes -> decode)", hidapi),
    ]


def measure_path(calibration, connection, n_packets: int, per_call: int = 2) -> float:
    """CPU seconds to read and decode n_packets through ``connection``, per_call reports a decode."""
    decoder = StreamDecoder(calibration)
    read = connection.read_report
    hosts = [0.0] * per_call
    start = time.process_time()
    for _ in range(n_packets // per_call):
        decoder.feed_many([read(61, 500) for _ in range(per_call)], hosts)
    return time.process_time() - start


def compare_transports(calibration, packets, n_samples: int, rounds: int = 7) -> float:
    paths = transport_connections(packets)
    best = {name: float("inf") for name, _ in paths}
    for _ in range(rounds):  # alternate, so a busy moment on the machine hits both paths
        for name, connection in paths:
            best[name] = min(best[name], measure_path(calibration, connection, len(packets)))
    print(f"transport paths, 2 reports per decode, best of {rounds} alternating rounds (CPU time):")
    for name, _ in paths:
        rate = n_samples / best[name]
        print(
            f"  {name:40s} {rate:12,.0f} samples/s   {1e6 * best[name] / len(packets):6.2f} µs per report"
        )
    (_, pyusb_s), (_, hidapi_s) = best.items()
    ratio = hidapi_s / pyusb_s
    verdict = "OK" if ratio <= TARGET_HID_OVER_USB else "TOO SLOW"
    print(
        f"hidapi path / pyusb path decode cost: {ratio:.3f} (target <= {TARGET_HID_OVER_USB:.2f}): {verdict}"
    )
    return ratio


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds", type=float, default=60.0, help="device seconds of packets to decode"
    )
    args = parser.parse_args(argv)
    calibration, packets, n = make_packets(args.seconds)
    print(f"decoding {len(packets)} packets ({n} samples, {args.seconds:g} s of 1056 data)")
    worst_share = 0.0
    for label, batch in (
        ("1 packet per call", 1),
        ("2 packets per call (driver, live)", 2),
        ("64 packets per call", 64),
    ):
        rate = measure(calibration, packets, n, batch)
        share = 100.0 * LIVE_SAMPLES_PER_S / rate
        worst_share = max(worst_share, share) if batch <= 2 else worst_share
        print(
            f"  {label:36s} {rate:12,.0f} samples/s   CPU for 250 samples/s: {share:.3f} % of one core"
        )
    verdict = "OK" if worst_share < TARGET_CPU_PCT else "TOO SLOW"
    print(
        f"live decode needs at most {worst_share:.3f} % of one core (target < {TARGET_CPU_PCT:g} %): {verdict}"
    )
    ratio = compare_transports(calibration, packets, n)
    return 0 if worst_share < TARGET_CPU_PCT and ratio <= TARGET_HID_OVER_USB else 1


if __name__ == "__main__":
    sys.exit(main())
