"""Decode throughput of the 1056 packet decoder, and the CPU share it needs for the live 250 samples/s.

Packets are made by the fake device's encoder (2 samples each, as the 1056 sends them, with
compass dropouts) and decoded as the driver does: one decoder call per batch of packets the
driver collects in one read (~16 ms: 2 packets) — the worst realistic case — and in large batches.
Run: .venv/bin/python benchmarks/bench_usb_decode.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from core.devices.usb.calibration_packet import typical_calibration  # noqa: E402
from core.devices.usb.packets import Converter, StreamDecoder, build_data_packet  # noqa: E402

LIVE_SAMPLES_PER_S = 250.0
TARGET_CPU_PCT = 2.0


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
    packets = [build_data_packet(4 * k, raw[k:k + 2], valid[k:k + 2]) for k in range(0, n, 2)]
    return calibration, packets, n


def measure(calibration, packets, n_samples, batch: int, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        decoder = StreamDecoder(calibration)
        start = time.process_time()
        for at in range(0, len(packets), batch):
            chunk = packets[at:at + batch]
            decoder.feed_many(chunk, [0.0] * len(chunk))
        best = min(best, time.process_time() - start)
    return n_samples / best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="device seconds of packets to decode")
    args = parser.parse_args(argv)
    calibration, packets, n = make_packets(args.seconds)
    print(f"decoding {len(packets)} packets ({n} samples, {args.seconds:g} s of 1056 data)")
    worst_share = 0.0
    for label, batch in (("1 packet per call", 1), ("2 packets per call (driver, live)", 2), ("64 packets per call", 64)):
        rate = measure(calibration, packets, n, batch)
        share = 100.0 * LIVE_SAMPLES_PER_S / rate
        worst_share = max(worst_share, share) if batch <= 2 else worst_share
        print(f"  {label:36s} {rate:12,.0f} samples/s   CPU for 250 samples/s: {share:.3f} % of one core")
    verdict = "OK" if worst_share < TARGET_CPU_PCT else "TOO SLOW"
    print(f"live decode needs at most {worst_share:.3f} % of one core (target < {TARGET_CPU_PCT:g} %): {verdict}")
    return 0 if worst_share < TARGET_CPU_PCT else 1


if __name__ == "__main__":
    sys.exit(main())
