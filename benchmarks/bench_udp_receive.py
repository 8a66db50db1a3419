"""Cost of receiving the UDP stream (``imuscope.core.devices.udp``): datagrams per CPU second checked
(``parse_datagram``) and placed in time (``DatagramTimeline``), unsigned and signed with a shared
key, next to plain ``json.loads`` of the same bytes (the peer: what taking a datagram costs with
no check at all), and the share of one core the live 250 datagrams/s take.

Run: .venv/bin/python benchmarks/bench_udp_receive.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from imuscope.core.devices.udp_datagrams import parse_datagram
from imuscope.core.devices.udp_timeline import DatagramTimeline
from imuscope.core.motion.pipeline import process_block
from imuscope.core.simulator import simulate
from imuscope.core.udp.auth import sign
from imuscope.core.udp.stream import sample_messages

LIVE_DATAGRAMS_PER_S = 250.0
KEY = b"0123456789abcdef0123456789abcdef"


def cpu_seconds(work, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        work()
        best = min(best, time.process_time() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated walk, s")
    args = parser.parse_args()
    block = simulate("walk", duration_s=args.seconds, seed=1)
    messages = sample_messages(block, process_block(block))
    signed = [sign(m, KEY) for m in messages]
    n = len(messages)

    def peer():
        for m in messages:
            json.loads(m)

    def checked(datagrams, key):
        def run():
            timeline = DatagramTimeline(0.004)
            for i, data in enumerate(datagrams):
                timeline.place(parse_datagram(data, key), i * 0.004)

        return run

    peer_s = cpu_seconds(peer)
    rows = [
        ("json.loads (peer)", peer_s),
        ("checked + placed", cpu_seconds(checked(messages, None))),
        ("signed: HMAC + checked + placed", cpu_seconds(checked(signed, KEY))),
    ]
    print(f"{n} datagrams of a simulated walk ({args.seconds:g} s at 4 ms)")
    for name, seconds in rows:
        print(
            f"  {name:34s} {n / seconds / 1000:7.1f} k/CPU s  {seconds / peer_s:5.2f}x the peer's time  "
            f"live 250/s: {100 * LIVE_DATAGRAMS_PER_S * seconds / n:.3f} % of a core"
        )


if __name__ == "__main__":
    main()
