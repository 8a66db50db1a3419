"""The headless live session (imuscope.core.session.live_session): the pipeline in a worker thread of its
own, a ring of results read by sequence number, clean shutdown. No Qt is imported here."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from imuscope.core.devices.replay import replay_url_for
from imuscope.core.logs import write_log
from imuscope.core.session import backend
from imuscope.core.session.live_comparison import LiveComparison
from imuscope.core.session.live_session import LiveSession
from imuscope.core.session.live_source import LiveSource
from imuscope.core.session.result_ring import ResultRing
from imuscope.core.simulator import simulate

FINITE_SIM = "sim://?scenario=walk&seed=3&duration_s=8"  # as fast as the host goes, then the end


def _wait(condition, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def _session_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "imuscope-live-session"]


def _run_to_the_end(source: LiveSource, session: LiveSession):
    """Start both, let the device end, stop the worker, take what it left (in this thread)."""
    source.start()
    session.start()
    _wait(source.reader.finished.is_set)
    session.close()
    while session.step():
        pass
    return session.read_since(0)


@pytest.mark.parametrize("in_reader", [False, True], ids=["worker thread", "reader thread"])
def test_the_worker_processes_every_sample_as_one_batch_run_of_the_same_pipeline_does(in_reader):
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.make_live_pipeline("default", True), in_reader=in_reader)
    try:
        rows = _run_to_the_end(source, session)
        samples, _ = source.ring.read_new(0)
    finally:
        session.close()
        source.close()
    assert len(samples) == 2000 and len(rows) == len(samples)  # 8 s at 250 Hz, no row lost
    assert rows.first_seq == 0 and rows.next_seq == len(samples)
    np.testing.assert_array_equal(rows.time_s, samples.time_s)
    oracle = backend.make_live_pipeline("default", True).process(
        samples
    )  # one call on the whole stream
    quat = np.column_stack([rows.column(name) for name in ("qw", "qx", "qy", "qz")])
    np.testing.assert_allclose(quat, oracle.quat, atol=1e-9)
    np.testing.assert_allclose(rows.column("pos_m_x"), oracle.pos_m[:, 0], atol=1e-9)
    assert session.steps > 1  # it ran in blocks, as they came, not once at the end
    np.testing.assert_allclose(session.newest.quat, oracle.quat[-1], atol=1e-9)
    assert session.error is None and not _session_threads()


def test_results_appear_without_the_caller_asking_and_close_joins_the_worker():
    source = LiveSource("sim://?scenario=mixed&realtime=1")
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    with session:
        source.start()
        _wait(lambda: session.ring.total_rows > 100, timeout_s=20.0)  # the test thread only waits
        assert [t.is_alive() for t in _session_threads()] == [True]
    assert not session.running and not _session_threads()
    session.close()  # idempotent
    source.close()
    assert not source.reader.running


def test_a_session_closed_before_it_started_leaves_no_thread_and_cannot_start():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.TiltHeadingPipeline())
    session.close()
    with pytest.raises(RuntimeError):
        session.start()
    source.close()
    assert not _session_threads()


def test_the_newest_rows_since_a_sequence_number():
    ring = ResultRing(100, ("a", "b"))
    ring.append({"time_s": np.arange(30.0), "a": np.arange(30.0) * 2})
    rows = ring.read_since(0, limit=5)  # the newest five only; the 25 before are said missed
    assert (rows.first_seq, rows.next_seq, rows.missed) == (25, 30, 25)
    np.testing.assert_array_equal(rows.column("a"), [50, 52, 54, 56, 58])
    assert np.isnan(rows.column("b")).all()  # a column not given is NaN
    ring.append({"time_s": np.arange(30.0, 250.0), "a": np.arange(30.0, 250.0) * 2})
    rows = ring.read_since(30)  # fell behind by more than the ring holds: the newest 100
    assert (rows.first_seq, rows.next_seq, rows.missed) == (150, 250, 120)
    np.testing.assert_array_equal(rows.time_s, np.arange(150.0, 250.0))
    assert len(ring.read_since(250)) == 0 and len(rows.since(240)) == 10


def test_a_reader_in_another_thread_never_sees_a_torn_or_reordered_row():
    ring = ResultRing(64, ("double",))
    done = threading.Event()

    def write():
        for start in range(0, 20000, 7):
            t = np.arange(start, start + 7, dtype=float)
            ring.append({"time_s": t, "double": 2 * t})
        done.set()

    writer = threading.Thread(target=write)
    writer.start()
    seq, seen = 0, 0
    while not done.is_set() or seq < ring.total_rows:
        rows = ring.read_since(seq)
        np.testing.assert_array_equal(rows.column("double"), 2 * rows.time_s)
        np.testing.assert_array_equal(rows.time_s, np.arange(rows.first_seq, rows.next_seq))
        seq, seen = rows.next_seq, seen + len(rows)
    writer.join()
    assert seq == ring.total_rows and seen > 0


class _FailsAfter:
    """A pipeline that works for ``good`` calls, then raises (an engine tripping on the data)."""

    def __init__(self, good: int):
        self.inner, self.good = backend.TiltHeadingPipeline(), good

    def process(self, block):
        self.good -= 1
        if self.good < 0:
            raise FloatingPointError("the engine diverged")
        return self.inner.process(block)


def test_a_failing_pipeline_is_replaced_by_tilt_and_heading_and_said_once():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, _FailsAfter(good=3))
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    assert len(rows) == 2000  # nothing lost across the swap
    assert isinstance(session.pipeline, backend.TiltHeadingPipeline)
    notices = session.take_notices()
    assert [n.kind for n in notices] == ["pipeline"] and "the engine diverged" in notices[0].text
    assert session.take_notices() == []


def test_a_failing_compared_engine_is_dropped_and_the_first_goes_on():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.TiltHeadingPipeline())
    session.set_comparison(LiveComparison(_FailsAfter(good=2), "broken"))
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    assert session.comparison is None and len(rows) == 2000
    assert [n.kind for n in session.take_notices()] == ["compare"]
    assert np.isfinite(rows.column("cmp_roll_deg")[:5]).any()  # it was compared while it worked
    assert np.isfinite(rows.column("roll_deg")).all()


def test_a_compared_engine_on_the_same_samples_gives_the_same_attitude():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    session.set_comparison(LiveComparison(backend.make_live_pipeline("default", True), "default"))
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    np.testing.assert_allclose(rows.column("cmp_yaw_deg"), rows.column("yaw_deg"), atol=1e-9)
    np.testing.assert_allclose(rows.column("cmp_pos_m_y"), rows.column("pos_m_y"), atol=1e-9)
    assert session.newest.compared_quat is not None


def test_reset_position_starts_the_positions_again_at_the_origin():
    source = LiveSource("sim://?scenario=walk&seed=3&duration_s=20")
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    try:
        source.start()
        for _ in range(600):  # walk a while, stepping in this thread
            session.step()
            if np.linalg.norm(session.newest.pos_m) > 2.0:
                break
            time.sleep(0.005)
        assert np.linalg.norm(session.newest.pos_m) > 2.0
        reset_at = session.reset_position()
        _wait(lambda: session.step() or session.ring.total_rows > reset_at + 5)
        after = session.read_since(reset_at)
    finally:
        session.close()
        source.close()
    assert after.first_seq == reset_at
    first = np.array([after.column(f"pos_m_{a}")[0] for a in "xyz"])
    assert np.linalg.norm(first) < 0.1  # walking on from the origin


def test_the_simulators_truth_only_when_asked_for():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    session.truth_wanted = True
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    assert np.isfinite(rows.column("err_total_deg")).all()
    assert (
        abs(rows.column("true_pos_m_x")[0] - rows.column("pos_m_x")[0]) < 1e-9
    )  # aligned at the start
    assert (
        np.nanmedian(rows.column("err_inclination_deg")) < 3.0
    )  # the tilt against the truth: small


def test_no_truth_is_evaluated_unless_a_plot_shows_it():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    assert (
        np.isnan(rows.column("err_total_deg")).all() and np.isnan(rows.column("true_pos_m_x")).all()
    )


class _Listener:
    def __init__(self):
        self.messages = []

    def send(self, block, results):
        self.messages.append((block.time_s.copy(), np.asarray(results.pos_m).copy()))


def test_every_released_sample_goes_to_the_streamer_with_the_positions_shown():
    source = LiveSource(FINITE_SIM)
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    streamer = _Listener()
    session.set_streamer(streamer)
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    sent_times = np.concatenate([t for t, _ in streamer.messages])
    np.testing.assert_array_equal(sent_times, rows.time_s)
    np.testing.assert_allclose(
        np.concatenate([p for _, p in streamer.messages])[:, 2], rows.column("pos_m_z")
    )


def test_a_log_plays_as_a_live_stream_through_the_same_session(tmp_path):
    block = simulate("walk", duration_s=6.0, seed=5)
    path = tmp_path / "walk.csv"
    write_log(path, block, {"source": "test"})
    source = LiveSource(replay_url_for(path, speed=0))
    session = LiveSession(source, backend.make_live_pipeline("default", True))
    try:
        rows = _run_to_the_end(source, session)
    finally:
        session.close()
        source.close()
    assert len(rows) == len(block)
    np.testing.assert_allclose(rows.time_s, block.time_s, atol=1e-6)
    np.testing.assert_allclose(rows.column("gyro_dps_z"), block.gyro_dps[:, 2], atol=1e-3)
    assert np.isnan(rows.column("err_total_deg")).all()  # a replayed log has no live truth


HEADLESS_RUN = r"""
import sys, time
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('PySide6', 'PyQt5', 'PyQt6', 'pyqtgraph', 'OpenGL', 'shiboken6'):
            raise ImportError(f'the live session must not import {name}')
sys.meta_path.insert(0, Blocker())
from imuscope.core.session import backend
from imuscope.core.session.live_session import LiveSession
from imuscope.core.session.live_source import LiveSource
source = LiveSource("sim://?scenario=walk&duration_s=4")
with LiveSession(source, backend.make_live_pipeline("default", True)) as session:
    source.start()
    source.reader.wait_finished(30)
    deadline = time.monotonic() + 30
    while session.ring.total_rows < 1000 and time.monotonic() < deadline:
        time.sleep(0.01)
source.close()
print(session.ring.total_rows)
"""


def test_a_live_session_runs_with_qt_blocked():
    import subprocess
    import sys
    from pathlib import Path

    result = subprocess.run(
        [sys.executable, "-c", HEADLESS_RUN],
        cwd=Path(__file__).resolve().parents[3],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "1000"


def test_result_rows_fill_a_plot_buffer_as_their_columns_would():
    from imuscope.core.session.buffers import RollingColumns

    ring = ResultRing(50, ("a", "b", "c"))
    t = np.r_[np.arange(10.0), np.arange(12.0, 20.0)]  # a silence between 9 and 12 s
    ring.append({"time_s": t, "a": t * 2, "c": t * 3})
    by_rows, by_columns = RollingColumns(40, ("c", "z", "a")), RollingColumns(40, ("c", "z", "a"))
    rows = ring.read_since(0)
    by_rows.append_rows(rows, break_gaps_s=1.5)
    by_columns.append(rows.as_columns(), break_gaps_s=1.5)
    np.testing.assert_array_equal(by_rows.time(), by_columns.time())
    for name in ("c", "z", "a"):
        np.testing.assert_array_equal(by_rows.column(name), by_columns.column(name))
    assert (
        np.isnan(by_rows.column("a")[10]) and np.isnan(by_rows.column("z")).all()
    )  # the gap row; no "z"


def test_in_the_readers_thread_each_block_is_processed_before_the_next_read():
    source = LiveSource("sim://?scenario=walk&seed=1&duration_s=3")
    names = []
    pipeline = backend.TiltHeadingPipeline()
    original = pipeline.process

    def process(block):
        names.append(threading.current_thread().name)
        return original(block)

    pipeline.process = process
    session = LiveSession(source, pipeline, in_reader=True).start()
    source.start()
    _wait(source.reader.finished.is_set)
    session.close()
    source.close()
    assert set(names) == {"imuscope-reader"} and session.ring.total_rows == 750
    assert not session.running and not _session_threads()
