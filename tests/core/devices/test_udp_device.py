"""A UDP stream as a device (``udp://:PORT``, ``imuscope.core.devices.udp``): what ``imuscope stream``
sends arrives as the samples it came from, with losses, repeats, restarts and silences handled."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.devices import open_device
from imuscope.core.errors import DeviceError
from imuscope.core.logs import open_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate
from imuscope.core.udp.stream import UdpStreamer

REPO = Path(__file__).resolve().parents[3]


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _drain(device, reads: int = 40) -> SampleBlock:
    blocks = [b for b in (device.read(0.05) for _ in range(reads)) if b is not None]
    return SampleBlock.concat(blocks)


def _send(port: int, messages) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        for message in messages:
            sender.sendto(
                message if isinstance(message, bytes) else json.dumps(message).encode(),
                ("127.0.0.1", port),
            )


def _sample(seq, t, gyro_z=1.0):
    return {
        "seq": seq,
        "timestamp": t,
        "acc_g": {"x": 0, "y": 0, "z": 1},
        "gyro_dps": {"x": 0, "y": 0, "z": gyro_z},
    }


def test_what_is_streamed_arrives_as_the_samples_it_came_from():
    port = _free_port()
    block = simulate("walk", duration_s=2.0, seed=1)
    results = process_block(block)
    with (
        open_device(f"udp://127.0.0.1:{port}") as device,
        UdpStreamer(("127.0.0.1", port)) as streamer,
    ):
        assert device.info.kind == "udp" and device.info.serial == f"udp-{port}"
        for start in range(0, len(block), 50):
            streamer.send(
                block.take(slice(start, start + 50)), results.take(slice(start, start + 50))
            )
            time.sleep(0.005)
        got = _drain(device)
    assert np.array_equal(got.time_s, block.time_s)
    np.testing.assert_allclose(got.acc_g, block.acc_g, rtol=1e-6, atol=1e-9)  # 7 significant digits
    np.testing.assert_allclose(got.gyro_dps, block.gyro_dps, rtol=1e-6, atol=1e-9)
    assert (
        np.array_equal(got.mag_valid, block.mag_valid) and (~got.mag_valid).sum() > 0
    )  # dropouts stay dropouts
    assert (
        device.counters.compass_dropouts == (~block.mag_valid).sum()
        and device.counters.bad_packets == 0
    )


def test_losses_repeats_bad_datagrams_and_a_restarted_sender():
    port = _free_port()
    with open_device(f"udp://127.0.0.1:{port}") as device:
        _send(
            port,
            [
                _sample(0, 0.004),
                _sample(1, 0.008),
                _sample(4, 0.020),  # 2 and 3 lost
                _sample(4, 0.020),
                _sample(3, 0.016),  # a repeat, one late
                b"not json",
                b"[1, 2]",
                json.dumps({"seq": 5}).encode(),  # bad
                {"seq": 6, "timestamp": 0.028, "gyro_dps": {"x": 1, "y": 2}},  # bad: no z
                _sample(0, 0.004, gyro_z=9.0),
                _sample(1, 0.008, gyro_z=9.0),  # the sender restarted:
                _sample(2, 0.012, gyro_z=9.0),
            ],
        )  # taken once three datagrams in a row confirm it
        got = _drain(device, 10)
        events = [event.kind for event in device.poll_events()]
    assert device.counters.lost_samples == 2 and device.counters.late_packets == 2
    assert (
        device.counters.bad_packets == 4
        and device.counters.reconnects == 1
        and "reconnected" in events
    )
    # the restart continues the timeline one interval after the last sample, never back
    assert got.time_s.tolist() == pytest.approx([0.004, 0.008, 0.020, 0.024, 0.028, 0.032])
    assert got.gyro_dps[:, 2].tolist() == [1.0, 1.0, 1.0, 9.0, 9.0, 9.0]
    assert np.isnan(got.mag_gauss).all() and not got.mag_valid.any()  # no compass in these messages


def test_a_silence_is_a_disconnection_and_the_next_datagram_a_reconnection():
    port = _free_port()
    with open_device(f"udp://127.0.0.1:{port}?quiet_s=0.2") as device:
        _send(port, [_sample(0, 0.004), _sample(1, 0.008), _sample(2, 0.012)])
        assert len(_drain(device, 2)) == 3
        time.sleep(0.3)
        assert device.read(0.05) is None
        _send(port, [_sample(3, 0.016)])
        assert len(_drain(device, 4)) == 1
        assert [event.kind for event in device.poll_events()] == [
            "connected",
            "disconnected",
            "reconnected",
        ]
        assert not device.exhausted  # it waits, as for a replugged 1056


def test_a_port_in_use_is_a_clear_error():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        with pytest.raises(DeviceError, match=f"cannot listen on 127.0.0.1:{port}"):
            open_device(f"udp://127.0.0.1:{port}").open()


def test_one_machine_streams_another_records_the_samples(tmp_path):
    """``imuscope stream`` (the simulator) into ``imuscope record --device udp://``: the log holds
    the simulator's own samples."""
    port = _free_port()
    log = tmp_path / "remote.csv"
    record = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            str(log),
            "--seconds",
            "1.5",
            "--device",
            f"udp://127.0.0.1:{port}",
        ],
        cwd=REPO,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(1.5)  # the recorder is listening
    stream = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "stream",
            f"127.0.0.1:{port}",
            "--seconds",
            "2",
            "--scenario",
            "rotate",
            "--seed",
            "3",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert stream.returncode == 0, stream.stderr
    assert record.wait(timeout=60) == 0, record.stderr.read()
    got = open_log(log)
    block = got.read_all()
    assert (
        got.header["device"] == f"UDP stream on 127.0.0.1:{port} (from this machine only, unsigned)"
        and len(block) == 375
    )  # 1.5 s at 4 ms
    truth = simulate("rotate", duration_s=2.0, seed=3)
    rows = np.searchsorted(truth.time_s, block.time_s)
    assert np.allclose(truth.time_s[rows], block.time_s, atol=1e-6)
    np.testing.assert_allclose(
        block.gyro_dps, truth.gyro_dps[rows], atol=1e-4
    )  # the log keeps 1e-4 °/s


def test_nan_and_repeated_keys_are_bad_datagrams_as_everywhere_json_is_read():
    port = _free_port()
    with open_device(f"udp://127.0.0.1:{port}") as device:
        _send(
            port,
            [
                b'{"seq": 0, "timestamp": NaN}',
                b'{"seq": 0, "timestamp": 1, "timestamp": 2}',
                b'{"seq": 0, "timestamp": 0.004, "gyro_dps": {"x": Infinity, "y": 0, "z": 0}}',
                b"\xff\xfe",
                _sample(0, 0.004),
                _sample(1, 0.008),
                _sample(2, 0.012),
            ],
        )
        got = _drain(device, 6)
    assert len(got) == 3 and device.counters.bad_packets == 4
