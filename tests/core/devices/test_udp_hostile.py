"""The UDP input under attack and under accident: where it listens, what a datagram must be to be
taken, how one wrong ``seq`` or ``timestamp`` costs that datagram only, and the shared key.
Everything on 127.0.0.1, every loop bounded."""

from __future__ import annotations

import json
import os
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imuscope.core.devices import open_device
from imuscope.core.devices.udp import bind_address
from imuscope.core.devices.udp_datagrams import Datagram, Rejected, parse_datagram
from imuscope.core.devices.udp_timeline import DatagramTimeline
from imuscope.core.errors import DeviceError
from imuscope.core.logs import open_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate
from imuscope.core.udp.auth import KeyFileError, read_key_file, sign, verify
from imuscope.core.udp.stream import UdpStreamer, parse_target

REPO = Path(__file__).resolve().parents[3]
KEY = b"0123456789abcdef0123456789abcdef"


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _sample(seq, t, gyro_z=1.0) -> dict:
    return {
        "seq": seq,
        "timestamp": t,
        "acc_g": {"x": 0, "y": 0, "z": 1},
        "gyro_dps": {"x": 0, "y": 0, "z": gyro_z},
    }


def _bytes(message) -> bytes:
    return message if isinstance(message, bytes) else json.dumps(message).encode()


def _send(port: int, messages, key: bytes | None = None) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        for message in messages:
            data = _bytes(message)
            sender.sendto(sign(data, key) if key else data, ("127.0.0.1", port))


def _drain(device, reads: int = 10) -> SampleBlock:
    return SampleBlock.concat(
        [b for b in (device.read(0.05) for _ in range(reads)) if b is not None]
    )


def _key_file(tmp_path, key: bytes = KEY, mode: int = 0o600) -> Path:
    path = tmp_path / "stream.key"
    path.write_bytes(key + b"\n")
    path.chmod(mode)
    return path


# --- where it listens -----------------------------------------------------------------------------
def test_a_port_alone_listens_on_this_machine_only_and_the_network_must_be_asked_for():
    assert bind_address("") == ("127.0.0.1", 9870) and bind_address(":9871") == ("127.0.0.1", 9871)
    assert bind_address("0.0.0.0:9870") == ("0.0.0.0", 9870) and bind_address("[::]:9870") == (
        "::",
        9870,
    )
    port = _free_port()
    with open_device(f"udp://:{port}") as device:
        assert device._socket.getsockname()[:2] == ("127.0.0.1", port)
        assert (
            device.info.name == f"UDP stream on 127.0.0.1:{port} (from this machine only, unsigned)"
        )
    port = _free_port()
    with open_device(f"udp://0.0.0.0:{port}") as device:
        assert device._socket.getsockname()[:2] == ("0.0.0.0", port)
        assert "from the network" in device.info.name  # what the status line and the log header say


def test_help_says_where_a_udp_device_listens():
    for command in ("record", "stream", "gui"):
        result = subprocess.run(
            [sys.executable, "-m", "app", command, "--help"],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=60,
        )
        text = " ".join(result.stdout.split())
        assert "udp://:9870 receives `imuscope stream` from this machine only" in text, command
        assert "udp://0.0.0.0:9870 listens to the network" in text and "--key-file" in text, command


# --- one datagram, checked -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "data, reason",
    [
        (b'{"seq": 1e400, "timestamp": 0.004}', "seq is not a whole number"),
        (b'{"seq": 5.0, "timestamp": 0.004}', "seq is not a whole number"),
        (b'{"seq": -1, "timestamp": 0.004}', "seq is not a whole number"),
        (b'{"seq": true, "timestamp": 0.004}', "seq is not a whole number"),
        (b'{"seq": "7", "timestamp": 0.004}', "seq is not a whole number"),
        (b'{"seq": 99999999999999999999999, "timestamp": 0.004}', "seq is not a whole number"),
        (b'{"seq": 1, "timestamp": 1e400}', "timestamp out of range"),
        (b'{"seq": 1, "timestamp": 1e300}', "timestamp out of range"),
        (b'{"seq": 1, "timestamp": "0.004"}', "no timestamp number"),
        (b'{"seq": 1}', "no timestamp number"),
        (
            b'{"seq": 1, "timestamp": 0.004, "acc_g": {"x": 1e308, "y": 0, "z": 1}}',
            "acc_g beyond the sensor's range",
        ),
        (
            b'{"seq": 1, "timestamp": 0.004, "acc_g": {"x": 1' + b"0" * 400 + b', "y": 0, "z": 1}}',
            "acc_g beyond the sensor's range",
        ),
        (
            b'{"seq": 1, "timestamp": 0.004, "gyro_dps": {"x": 2000, "y": 0, "z": 0}}',
            "gyro_dps beyond the sensor's range",
        ),
        (
            b'{"seq": 1, "timestamp": 0.004, "mag_gauss": {"x": -40, "y": 0, "z": 0}}',
            "mag_gauss beyond the sensor's range",
        ),
        (
            b'{"seq": 1, "timestamp": 0.004, "gyro_dps": {"x": "1", "y": 0, "z": 0}}',
            "gyro_dps is not three numbers",
        ),
        (
            b'{"seq": 1, "timestamp": 0.004, "gyro_dps": {"x": 1, "y": 0}}',
            "gyro_dps is not three numbers",
        ),
        (b'{"seq": 1, "timestamp": 0.004, "gyro_dps": [1, 0, 0]}', "gyro_dps is not three numbers"),
        (
            b'{"seq": 1, "timestamp": 0.004, "acc_g": {"x": -1e400, "y": 0, "z": 1}}',
            "acc_g holds a number that is not finite",
        ),
        (b"[" * 5000 + b"]" * 5000, "too long"),
        (b"[" * 3000 + b"]" * 3000, "not JSON"),  # nested beyond the parser's recursion limit
        (b'"just text"', "not a JSON object"),
    ],
)
def test_a_bad_datagram_is_refused_with_its_reason(data, reason):
    with pytest.raises(Rejected) as refused:
        parse_datagram(data)
    assert refused.value.reason.startswith(reason)


_VALID = json.dumps(
    {
        "seq": 41,
        "timestamp": 0.168,
        "acc_g": {"x": 0.05, "y": 0.03, "z": 0.99},
        "gyro_dps": {"x": -0.14, "y": -0.06, "z": 0.04},
        "mag_gauss": {"x": 0.19, "y": 0.22, "z": -0.5},
    }
).encode()


@settings(max_examples=400, deadline=None)
@given(
    st.one_of(
        st.binary(max_size=300),
        st.lists(
            st.tuples(st.integers(0, len(_VALID) - 1), st.integers(0, 255)), min_size=1, max_size=6
        ),
    )
)
def test_no_datagram_makes_the_parser_raise_anything_but_a_refusal(fuzz):
    """Random bytes and the valid message with a few bytes changed: a Datagram within the ranges, or Rejected."""
    if isinstance(fuzz, bytes):
        data = fuzz
    else:
        data = bytearray(_VALID)
        for at, value in fuzz:
            data[at] = value
        data = bytes(data)
    for key in (None, KEY):
        try:
            got = parse_datagram(data, key)
        except Rejected:
            continue
        assert key is None and np.isfinite(got.timestamp_s)
        for reading, limit in ((got.acc_g, 7.65), (got.gyro_dps, 600.15), (got.mag_gauss, 6.15)):
            assert reading is None or max(abs(v) for v in reading) <= limit


def test_a_reading_the_1056_can_make_is_taken_to_its_full_scale():
    got = parse_datagram(
        json.dumps(
            {
                "seq": 3,
                "timestamp": 12.5,
                "acc_g": {"x": -5.1, "y": 5.0, "z": 1},
                "gyro_dps": {"x": -400.1, "y": 0, "z": 399},
                "quat": {"w": 1},
            }
        ).encode()
    )
    assert got == Datagram(3, 12.5, (-5.1, 5.0, 1.0), (-400.1, 0.0, 399.0), None)


# --- seq and time: a wrong one costs itself only ---------------------------------------------------
def _place_all(timeline, datagrams, arrivals=None):
    taken = []
    for i, datagram in enumerate(datagrams):
        arrival = arrivals[i] if arrivals is not None else datagram.timestamp_s
        taken += timeline.place(datagram, arrival)
    return taken


def _chain(first_seq, first_t, n, interval=0.004):
    return [
        Datagram(first_seq + i, first_t + i * interval, (0, 0, 1), None, None) for i in range(n)
    ]


@pytest.mark.parametrize(
    "stray",
    [
        Datagram(10**15, 0.1, (0, 0, 1), None, None),  # a huge seq
        Datagram(21, 1e9, (0, 0, 1), None, None),  # a huge time stamp
        Datagram(2**63 - 1, 1e10, (0, 0, 1), None, None),  # both, at their limits
        Datagram(0, 0.0, (0, 0, 1), None, None),  # a forged restart
        Datagram(
            21, 0.07, (0, 0, 1), None, None
        ),  # time a little back, seq on: neither late nor next
    ],
)
def test_one_stray_datagram_costs_itself_and_nothing_after_it(stray):
    stream = _chain(0, 0.004, 40)
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, stream[:20] + [stray] + stream[20:])
    assert [d for _, d in taken] == stream  # every real sample, in order, none shifted
    assert [t for t, _ in taken] == [d.timestamp_s for d in stream]
    assert timeline.unconfirmed == 1 and timeline.restarts == 0 and timeline.lost_samples == 0


def test_a_stray_first_datagram_cannot_anchor_the_timeline():
    stream = _chain(0, 0.004, 10)
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, [Datagram(10**12, 5e9, (0, 0, 1), None, None)] + stream)
    assert [t for t, _ in taken] == [d.timestamp_s for d in stream] and timeline.unconfirmed == 1


def test_a_jump_the_following_datagrams_confirm_is_taken():
    """A sender that restarts (seq from 0, its clock from 0) continues the timeline one interval on;
    an outage the receiver's clock saw pass stays a gap, its samples counted as lost."""
    before = _chain(100, 10.0, 10)
    restarted = _chain(0, 0.004, 10)
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, before + restarted)
    assert len(taken) == 20 and timeline.restarts == 1 and timeline.unconfirmed == 0
    assert np.allclose(
        np.diff([t for t, _ in taken]), 0.004
    )  # on from the last sample, no leap, no step back

    after_outage = _chain(
        109 + 1250, 10.036 + 5.0, 10
    )  # 5 s lost, the receiver's clock saw 5 s pass
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, before + after_outage)
    assert len(taken) == 20 and timeline.gaps == 1 and timeline.restarts == 0
    assert taken[10][0] == pytest.approx(15.036) and timeline.lost_samples == 1249

    clock_set = _chain(
        110, 10.036 + 3600.0, 10
    )  # the sender's clock jumped an hour ahead, in 4 ms of ours
    arrivals = [d.timestamp_s for d in before] + [10.04 + 0.004 * i for i in range(10)]
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, before + clock_set, arrivals)
    assert timeline.restarts == 1 and taken[10][0] == pytest.approx(10.036 + 0.004)


def test_a_second_sender_on_the_port_is_dropped_and_the_first_goes_on():
    ours, theirs = _chain(0, 0.004, 50), _chain(7000, 500.0, 50)
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, ours[:10] + [d for pair in zip(theirs, ours[10:]) for d in pair])
    assert [d for _, d in taken] == ours and timeline.unconfirmed == 40 and timeline.restarts == 0


def test_two_senders_from_the_start_give_one_stream_whole_never_flipping():
    ours, theirs = _chain(0, 0.004, 50), _chain(7000, 500.0, 50)
    timeline = DatagramTimeline(0.004)
    taken = [d for _, d in _place_all(timeline, [d for pair in zip(theirs, ours) for d in pair])]
    assert taken in (theirs, ours[2:])  # the first confirmed is kept; the other dropped throughout
    assert timeline.restarts == 0 and np.all(np.diff([d.timestamp_s for d in taken]) > 0)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 399),
            st.sampled_from(["seq", "time", "both", "back", "repeat"]),
            st.integers(1, 2),
        ),
        max_size=12,
    )
)
def test_any_pair_of_wrong_datagrams_anywhere_leaves_every_real_sample(strays):
    """Up to two wrong datagrams in a row, anywhere in 400 samples: every real one is taken, at
    its own time, and the timeline only moves forward."""
    stream = _chain(0, 0.004, 400)
    wrong = {
        "seq": lambda d: Datagram(d.seq + 10**9, d.timestamp_s, None, None, None),
        "time": lambda d: Datagram(d.seq, d.timestamp_s + 1e6, None, None, None),
        "both": lambda d: Datagram(d.seq * 7 + 10**6, -d.timestamp_s * 1e3, None, None, None),
        "back": lambda d: Datagram(0, 0.0, None, None, None),
        "repeat": lambda d: d,
    }
    at = {}
    for index, kind, count in strays:
        at.setdefault(index, []).extend([kind] * count)
    fed = []
    for i, datagram in enumerate(stream):
        fed.append(datagram)
        fed.extend(wrong[kind](datagram) for kind in at.get(i, [])[:2])
    timeline = DatagramTimeline(0.004)
    taken = _place_all(timeline, fed)
    assert [d for _, d in taken] == stream and [t for t, _ in taken] == [
        d.timestamp_s for d in stream
    ]


# --- end to end: a recording survives a hostile stream ---------------------------------------------
def _record(port, seconds, *extra):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            *extra,
            "--seconds",
            str(seconds),
            "--device",
            f"udp://127.0.0.1:{port}",
        ],
        cwd=REPO,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_listening(port, process, timeout_s=30.0) -> None:
    """Until the recorder's socket is bound (binding the port ourselves then fails)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and process.poll() is None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                return
        time.sleep(0.05)
    raise AssertionError("the recorder never listened")


def test_a_recording_survives_the_datagrams_that_used_to_end_or_empty_it(tmp_path):
    """``"seq": 1e400`` ended the recording (exit 2); a huge seq or timestamp dropped every sample
    after it (exit 0); 1e308 was logged as a reading. Now each costs itself, and the summary says so."""
    port = _free_port()
    log = tmp_path / "hostile.csv"
    record = _record(port, 0.8, str(log))
    _wait_listening(port, record)
    hostile = {
        50: b'{"seq": 1e400, "timestamp": 0.2}',
        100: _bytes(_sample(10**18, 0.4)),
        150: _bytes(_sample(151, 1e9)),
        175: b'{"seq": 176, "timestamp": 0.7, "acc_g": {"x": 1e308, "y": 0, "z": 1}}',
        180: b"\x1b]0;owned\x07",
        190: _bytes(_sample(0, 0.0)),
    }
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        for seq in range(300):  # 1.2 s of 4 ms samples, sent in 0.6 s
            if seq in hostile:
                sender.sendto(hostile[seq], ("127.0.0.1", port))
            sender.sendto(_bytes(_sample(seq, 0.004 * (seq + 1))), ("127.0.0.1", port))
            if seq % 10 == 0:
                time.sleep(0.02)
    assert record.wait(timeout=60) == 0
    stderr = record.stderr.read()
    block = open_log(log).read_all()
    assert len(block) == 200 and np.allclose(
        np.diff(block.time_s), 0.004
    )  # 0.8 s: every real sample
    assert np.abs(block.acc_g).max() <= 1.0
    assert (
        "seq is not a whole number from 0" in stderr and "acc_g beyond the sensor's range" in stderr
    )
    assert "did not confirm" in stderr and "not JSON" in stderr and "\x1b" not in stderr
    assert "Traceback" not in stderr


# --- the shared key --------------------------------------------------------------------------------
def test_a_signed_datagram_stays_one_json_object_and_any_change_breaks_its_tag():
    message = _bytes(_sample(4, 0.02))
    signed = sign(message, KEY)
    assert (
        json.loads(signed)["hmac"] == json.loads(signed)["hmac"].lower()
        and len(json.loads(signed)["hmac"]) == 64
    )
    assert verify(signed, KEY) == message
    assert verify(signed, KEY[::-1]) is None and verify(message, KEY) is None
    for i in range(len(signed)):  # every single byte flipped
        tampered = signed[:i] + bytes([signed[i] ^ 0x01]) + signed[i + 1 :]
        assert verify(tampered, KEY) is None, i


def test_with_a_key_only_signed_datagrams_are_taken_the_rest_counted(tmp_path):
    port = _free_port()
    key_file = _key_file(tmp_path)
    with open_device(f"udp://127.0.0.1:{port}?key_file={key_file}") as device:
        assert device.info.name.endswith("(from this machine only, signed)")
        _send(port, [_sample(0, 0.004), _sample(1, 0.008)])  # unsigned
        _send(port, [_sample(2, 0.012)], key=KEY[::-1])  # another key
        _send(port, [_sample(i, 0.004 * (i + 1)) for i in range(3, 9)], key=KEY)
        got = _drain(device)
    assert got.time_s.tolist() == pytest.approx([0.016, 0.020, 0.024, 0.028, 0.032, 0.036])
    assert device.counters.unauthenticated == 3 and device.counters.bad_packets == 3
    assert "3 not authenticated" in device.dropped_summary()


@pytest.mark.parametrize(
    "content, says",
    [
        (b"short\n", "the key is 5 bytes; it needs at least 16"),
        (b"\n\n   \n", "the key is 0 bytes"),
        (b"k" * 5000, "at most 4096 bytes"),
    ],
)
def test_a_key_file_that_cannot_be_a_key_is_refused(tmp_path, content, says):
    path = tmp_path / "k"
    path.write_bytes(content)
    path.chmod(0o600)
    with pytest.raises(KeyFileError, match=says):
        read_key_file(path)


def test_a_key_file_must_be_a_regular_file_and_is_never_waited_on(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path, says in (
        (fifo, "not a regular file"),
        (tmp_path, "not a regular file"),
        (Path("/dev/zero"), "not a regular file"),
        (tmp_path / "missing", "cannot read the key file"),
    ):
        with pytest.raises(KeyFileError, match=says):
            read_key_file(path)


def test_a_key_others_can_read_is_used_with_a_warning(tmp_path):
    assert read_key_file(_key_file(tmp_path)).warnings == ()
    shared = read_key_file(_key_file(tmp_path, mode=0o644))
    assert (
        shared.key == KEY
        and "other users of this machine can read or change the key" in shared.warnings[0]
    )
    assert "chmod 600" in shared.warnings[0]
    assert stat.S_IMODE((tmp_path / "stream.key").stat().st_mode) == 0o644  # told, not changed


def test_the_sender_signs_with_a_key_from_its_target_or_option(tmp_path):
    key_file = _key_file(tmp_path)
    assert parse_target(f"udp://127.0.0.1:9870?key_file={key_file}") == (
        ("127.0.0.1", 9870),
        str(key_file),
    )
    with pytest.raises(ValueError, match="unknown option 'key'"):
        parse_target("127.0.0.1:9870?key=secret")
    block = simulate("rotate", duration_s=0.2, seed=1)
    port = _free_port()
    with (
        open_device(f"udp://127.0.0.1:{port}?key_file={key_file}") as device,
        UdpStreamer.for_target(f"127.0.0.1:{port}?key_file={key_file}") as streamer,
    ):
        streamer.send(block, process_block(block))
        got = _drain(device)
    assert np.array_equal(got.time_s, block.time_s) and device.counters.unauthenticated == 0


def test_imuscope_stream_with_a_key_into_record_with_the_same_key(tmp_path):
    key_file = _key_file(tmp_path)
    port = _free_port()
    log = tmp_path / "signed.csv"
    record = _record(port, 1.0, str(log), "--key-file", str(key_file))
    _wait_listening(port, record)
    stream = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "stream",
            f"127.0.0.1:{port}",
            "--seconds",
            "1.5",
            "--key-file",
            str(key_file),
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
    assert record.wait(timeout=60) == 0
    stderr = record.stderr.read()
    assert len(open_log(log).read_all()) == 250, stderr
    assert f"UDP stream on 127.0.0.1:{port} (from this machine only, signed)" in stderr


def test_a_bad_key_file_stops_the_command_before_it_listens(tmp_path):
    short = tmp_path / "short.key"
    short.write_text("abc")
    for argv in (
        [
            "record",
            str(tmp_path / "x.csv"),
            "--seconds",
            "1",
            "--device",
            "udp://:9",
            "--key-file",
            str(short),
        ],
        ["stream", "127.0.0.1:9", "--seconds", "1", "--key-file", str(short)],
        ["record", str(tmp_path / "x.csv"), "--seconds", "1", "--key-file", str(short)],
    ):
        result = subprocess.run(
            [sys.executable, "-m", "app", *argv],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
        assert (
            "the key is 3 bytes" in result.stderr
            or "--key-file is for a udp:// device" in result.stderr
        )
    assert not (tmp_path / "x.csv").exists()


def test_a_wrong_query_value_is_a_device_error():
    with pytest.raises(DeviceError, match="interval_ms"):
        open_device("udp://:9870?interval_ms=0")
