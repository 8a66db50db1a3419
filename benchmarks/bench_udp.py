"""Cost of the live UDP output (``imuscope.core.udp.stream``): messages per second formatted and sent, and
the share of one core the live 250 samples/s needs, next to ``json.dumps`` of the same content.

Each frame's samples (6 at 40 frames/s, as the window sends them) are formatted and handed to a
local socket that a receiver drains; the peer builds the same nested dicts and ``json.dumps`` them.
Run: .venv/bin/python benchmarks/bench_udp.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import json
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from imuscope.core.frames import quat_to_euler_deg  # noqa: E402
from imuscope.core.motion.pipeline import process_block  # noqa: E402
from imuscope.core.simulator import simulate  # noqa: E402
from imuscope.core.udp.stream import UdpStreamer, sample_messages  # noqa: E402

LIVE_SAMPLES_PER_S = 250.0
SAMPLES_PER_FRAME = 6


def json_dumps_messages(block, results) -> list[bytes]:
    """The peer: the same messages as dicts through the standard library's encoder."""
    euler = quat_to_euler_deg(results.quat)
    out = []
    for i in range(len(block)):
        message = {"seq": i, "timestamp": float(block.time_s[i])}
        for key, names, values, valid in (
            ("acc_g", "xyz", block.acc_g, block.acc_valid),
            ("gyro_dps", "xyz", block.gyro_dps, block.gyro_valid),
            ("mag_gauss", "xyz", block.mag_gauss, block.mag_valid),
            ("quat", "wxyz", results.quat, None),
            ("euler_deg", ("roll", "pitch", "yaw"), euler, None),
            ("lin_acc_mps2", "xyz", results.lin_acc_mps2, None),
            ("vel_mps", "xyz", results.vel_mps, None),
            ("pos_m", "xyz", results.pos_m, None),
        ):
            if valid is None or valid[i]:
                message[key] = {name: round(float(v), 7) for name, v in zip(names, values[i])}
        message["stationary"] = int(results.stationary[i])
        out.append(json.dumps(message).encode())
    return out


def cpu_seconds(work) -> float:
    start = time.process_time()
    work()
    return time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated seconds of a walk")
    args = parser.parse_args()
    block = simulate("walk", duration_s=args.seconds, seed=1)
    results = process_block(block)
    frames = [slice(k, k + SAMPLES_PER_FRAME) for k in range(0, len(block), SAMPLES_PER_FRAME)]
    pieces = [(block.take(rows), results.take(rows)) for rows in frames]
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    receiver.setblocking(False)

    def drain():
        try:
            while True:
                receiver.recv(4096)
        except BlockingIOError:
            pass

    with UdpStreamer(receiver.getsockname()) as streamer:

        def send_all():
            for piece in pieces:
                streamer.send(*piece)
                drain()

        def format_ours():
            for piece in pieces:
                sample_messages(*piece)

        def format_peer():
            for piece in pieces:
                json_dumps_messages(*piece)

        timings = {
            name: min(cpu_seconds(work) for _ in range(3))
            for name, work in (("sent", send_all), ("ours", format_ours), ("peer", format_peer))
        }
    receiver.close()
    n = len(block)
    sizes = [len(m) for m in sample_messages(block, results)]
    print(
        f"{n} samples of a simulated walk, {SAMPLES_PER_FRAME} a frame; {np.mean(sizes):.0f} bytes a message "
        f"on average, {max(sizes)} at most"
    )
    print(
        f"formatted (imuscope.core.udp.stream): {n / timings['ours'] / 1e3:.1f} k messages per CPU second"
    )
    print(
        f"formatted (json.dumps, same content): {n / timings['peer'] / 1e3:.1f} k/s "
        f"→ ours {timings['peer'] / timings['ours']:.2f}× as fast"
    )
    print(
        f"formatted and sent to a local socket: {n / timings['sent'] / 1e3:.1f} k/s; "
        f"the live {LIVE_SAMPLES_PER_S:.0f} samples/s take {100 * LIVE_SAMPLES_PER_S * timings['sent'] / n:.2f} % "
        "of one core"
    )


if __name__ == "__main__":
    main()
