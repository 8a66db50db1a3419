"""Live output over UDP (``imuscope.core.udp.stream``, ``imuscope stream``): each sample as one JSON datagram
that a listener such as PlotJuggler can read, carrying the pipeline's own results."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.devices import open_device
from imuscope.core.frames import quat_to_euler_deg
from imuscope.core.motion.pipeline import LivePipeline, ReleasedSamples, process_block
from imuscope.core.logs.results import Results
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate
from imuscope.core.udp.stream import MAX_DATAGRAM_BYTES, UdpStreamer, parse_address, sample_messages
from tests.support.udp_listener import strict_json

REPO = Path(__file__).resolve().parents[3]


def _vector(message, key, names="xyz"):
    return [message[key][name] for name in names]


def test_each_sample_goes_out_as_one_datagram_carrying_its_result(udp_listener):
    block = simulate("figure8", duration_s=4.0, seed=3)
    results = process_block(block, engine="tuned")
    with UdpStreamer(parse_address(udp_listener.address)) as streamer:
        for start in range(0, len(block), 50):  # as the live view sends: a few samples a frame
            rows = slice(start, start + 50)
            streamer.send(block.take(rows), results.take(rows))
            udp_listener.take(len(block.take(rows)))
        assert streamer.sent == len(block) and streamer.dropped == 0
    messages = udp_listener.messages
    assert [m["seq"] for m in messages] == list(range(len(block)))
    assert [
        m["timestamp"] for m in messages
    ] == block.time_s.tolist()  # every digit of the device time
    got = {
        key: np.array([_vector(m, key, names) for m in messages])
        for key, names in (
            ("quat", "wxyz"),
            ("lin_acc_mps2", "xyz"),
            ("vel_mps", "xyz"),
            ("pos_m", "xyz"),
            ("acc_g", "xyz"),
            ("gyro_dps", "xyz"),
            ("euler_deg", ("roll", "pitch", "yaw")),
        )
    }
    for key, expected in (
        ("quat", results.quat),
        ("lin_acc_mps2", results.lin_acc_mps2),
        ("vel_mps", results.vel_mps),
        ("pos_m", results.pos_m),
        ("acc_g", block.acc_g),
        ("gyro_dps", block.gyro_dps),
        ("euler_deg", quat_to_euler_deg(results.quat)),
    ):
        np.testing.assert_allclose(
            got[key], expected, rtol=1e-6, atol=1e-9, err_msg=key
        )  # 7 significant digits
    assert [m["stationary"] for m in messages] == results.stationary.astype(int).tolist()
    assert (
        np.ptp(got["pos_m"][:, 0]) > 0.5
    )  # the figure-eight moved, so the positions are not all zero


def test_a_sensor_without_a_reading_is_left_out_not_sent_as_nan():
    block = simulate("rest", duration_s=0.2, seed=1)
    block.mag_valid[5:10] = False  # a compass dropout
    block.mag_gauss[5:10] = np.nan
    block.acc_valid[20] = False  # a saturated accelerometer: its clamped value is not a reading
    results = process_block(block)
    messages = [strict_json(m) for m in sample_messages(block, results)]
    assert all("mag_gauss" not in m for m in messages[5:10]) and all(
        "mag_gauss" in m for m in messages[10:]
    )
    assert "acc_g" not in messages[20] and "acc_g" in messages[19]
    assert all(key in messages[7] for key in ("quat", "euler_deg", "pos_m", "gyro_dps"))


def test_the_widest_message_fits_one_unfragmented_datagram():
    wide = np.full((1, 3), -1.234567e-300)
    block = SampleBlock(
        time_s=np.array([123456789.123456789]), acc_g=wide, gyro_dps=wide, mag_gauss=wide
    )
    results = Results(
        block.time_s, np.full((1, 4), -1.234567e-150), wide, wide, wide, np.array([True])
    )
    message = sample_messages(block, results, first_seq=2**63)[0]
    sent = strict_json(message)
    assert all(
        key in sent for key in ("acc_g", "gyro_dps", "mag_gauss", "quat", "euler_deg", "pos_m")
    )
    assert (
        len(message) < MAX_DATAGRAM_BYTES <= 1280 - 48
    )  # IPv6's minimum MTU less its and UDP's headers


@pytest.mark.parametrize(
    "text, expected",
    [
        ("127.0.0.1:9870", ("127.0.0.1", 9870)),
        ("localhost", ("localhost", 9870)),
        (" host.lan:1 ", ("host.lan", 1)),
        ("[::1]:5000", ("::1", 5000)),
        ("[fe80::1]", ("fe80::1", 9870)),
    ],
)
def test_addresses_are_read_as_host_and_port(text, expected):
    assert parse_address(text) == expected


@pytest.mark.parametrize(
    "text, says",
    [
        ("", "no address"),
        (":9870", "no host"),
        ("host:port", "must be a number"),
        ("host:70000", "from 1 to 65535"),
        ("::1:9870", "[ADDRESS]:PORT"),
        ("[::1", "[ADDRESS]:PORT"),
    ],
)
def test_a_wrong_address_is_refused_saying_why(text, says):
    with pytest.raises(ValueError) as error:
        parse_address(text)
    assert says in str(error.value)


def test_a_refused_send_is_counted_and_never_raises():
    block = simulate("rest", duration_s=0.1, seed=1)
    results = process_block(block)
    # broadcast without SO_BROADCAST: the kernel refuses every datagram (EACCES)
    with UdpStreamer(("255.255.255.255", 9870)) as streamer:
        assert streamer.send(block, results) == 0
        assert streamer.dropped == len(block) and streamer.sent == 0
        assert "ermission" in streamer.last_error


def test_samples_are_paired_with_the_results_an_engine_releases_later():
    """The seed engine's moving average holds samples back; each released result gets its sample."""
    block = simulate("rotate", duration_s=3.0, seed=2)
    pipeline, pairing = LivePipeline("seed"), ReleasedSamples()
    times, result_times = [], []
    for start in range(0, len(block), 7):
        chunk = block.take(slice(start, start + 7))
        results = pipeline.process(chunk)
        paired = pairing.pair(chunk, results)
        assert len(paired) == len(results)
        times += paired.time_s.tolist()
        result_times += results.time_s.tolist()
    assert len(times) < len(block)  # the engine kept some back: the pairing had work to do
    results = pipeline.flush()
    times += pairing.pair(SampleBlock.empty(), results).time_s.tolist()
    result_times += results.time_s.tolist()
    assert times == result_times == block.time_s.tolist()


def _run_stream(*args, env=None, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "app", "stream", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def test_imuscope_stream_sends_the_live_pipelines_results_in_real_time(udp_listener):
    url = "sim://?scenario=rotate&seed=5"
    udp_listener.drain_in_background()
    run = _run_stream(udp_listener.address, "--seconds", "2", "--device", url + "&realtime=1")
    messages = udp_listener.join()
    assert run.returncode == 0, run.stderr
    assert f"udp://{udp_listener.address}: 500 messages" in run.stderr
    assert [m["seq"] for m in messages] == list(
        range(500)
    )  # paced in real time: none lost on the way
    # the same two seconds through the live pipeline here: the stream carries exactly its results
    with open_device(url + "&realtime=0&duration_s=2") as device:
        block = SampleBlock.concat(list(iter(lambda: device.read(0.5), None)))
    expected = LivePipeline("default").process(block)
    assert [m["timestamp"] for m in messages] == expected.time_s.tolist()
    np.testing.assert_allclose(
        [_vector(m, "quat", "wxyz") for m in messages], expected.quat, rtol=1e-6, atol=1e-9
    )
    np.testing.assert_allclose(
        [_vector(m, "vel_mps") for m in messages], expected.vel_mps, rtol=1e-6, atol=1e-9
    )


def test_imuscope_stream_over_usb_sends_the_vendors_averaged_events(udp_listener):
    env = dict(
        os.environ, IMUSCOPE_USB_BACKEND="imuscope.core.devices.usb.fake_backend:fake_1042_backend"
    )
    udp_listener.drain_in_background()
    run = _run_stream(
        udp_listener.address, "--device", "usb", "--interval-ms", "16", "--seconds", "1", env=env
    )
    messages = udp_listener.join()
    assert run.returncode == 0, run.stderr
    steps = np.diff([m["timestamp"] for m in messages])
    assert len(messages) >= 60 and np.allclose(
        steps, 0.016
    )  # one event per 16 ms, not the 4 ms samples
    assert all(m["stationary"] == 1 for m in messages[30:])  # the fake 1056 lies still
    assert max(abs(v) for m in messages for v in _vector(m, "pos_m")) < 1e-3


def test_imuscope_stream_refuses_a_wrong_address_before_opening_a_device():
    run = _run_stream("localhost:99999", "--device", "usb://NO-SUCH-SERIAL")
    assert run.returncode == 2
    assert (
        "imuscope stream: 'localhost:99999': the port must be a number from 1 to 65535"
        in run.stderr
    )


def test_imuscope_stream_can_record_what_it_streams(udp_listener, tmp_path):
    from imuscope.core.logs import open_log

    log = tmp_path / "streamed.csv"
    udp_listener.drain_in_background()
    run = _run_stream(
        udp_listener.address, "--seconds", "1", "--scenario", "rotate", "--record", str(log)
    )
    messages = udp_listener.join()
    assert run.returncode == 0, run.stderr
    assert f"{log}: 250 samples" in run.stderr
    recorded = open_log(log)
    block = recorded.read_all()
    np.testing.assert_allclose(
        [m["timestamp"] for m in messages], block.time_s, rtol=0, atol=5e-7
    )  # the same samples
    assert len(messages) == len(block) == 250
    np.testing.assert_allclose(
        [_vector(m, "gyro_dps") for m in messages], block.gyro_dps, atol=1e-4
    )
    assert (
        recorded.header["serial"] == "SIM-1056" and block.true_quat is not None
    )  # the simulator's truth kept


def test_imuscope_stream_takes_its_engine_from_a_setup(udp_listener, tmp_path):
    from imuscope.app.settings import Settings
    from imuscope.app.setup_file import write_setup

    setup = write_setup(
        Settings(engine="vqf", engine_params={"vqf": {"tauMag": 2.0}}), tmp_path / "study.json"
    )
    udp_listener.drain_in_background()
    run = _run_stream(
        udp_listener.address,
        "--seconds",
        "0.5",
        "--device",
        "sim://?scenario=rotate&seed=5&realtime=1",
        "--setup",
        str(setup),
    )
    udp_listener.join()
    assert run.returncode == 0, run.stderr
    assert (
        "(engine vqf:tauMag=2; Ctrl+C stops)" in run.stderr
    )  # live: the setup's engine with its parameters
