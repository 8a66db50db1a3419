"""The live pipeline off the GUI thread: a device's samples → results, in a worker of its own.

A :class:`LiveSession` sits on a started or not yet started :class:`~imuscope.core.session.live_source.LiveSource`.
A listener on the source's reader thread only wakes the session's worker thread; the worker
pulls what is new (at the data interval), runs the live pipeline, the compared engine, the
ground truth (the simulator's) and the UDP output on it, and appends each released sample's
display-frame columns to a :class:`~imuscope.core.session.result_ring.ResultRing`. The window pulls the
newest rows since the sequence number it last saw, on its display timer, and only draws: a slow
engine or a busy worker never stalls the window, and a busy window never stalls the pipeline or
a recording (the reader thread does no processing of its own).

Everything the window changes while live (another pipeline, the compared engine, the UDP
streamer, Reset position, the data interval) goes through a method here that takes ``lock``,
the lock each processing step holds: a change lands between two steps, never inside one.
What the worker wants said (an engine that failed and was replaced) waits in :meth:`take_notices`.
``close()`` stops and joins the worker (idempotent); it leaves the source to its owner.
"""

from __future__ import annotations

import collections
import threading
import time
from dataclasses import dataclass, replace

import numpy as np

from imuscope.core.motion.pipeline import ReleasedSamples
from imuscope.core.session.display_frame import (
    compare_attitude_columns,
    display_columns,
    reference_columns,
)
from imuscope.core.session.plot_table import all_columns
from imuscope.core.session.result_ring import ResultRing, ResultRows
from imuscope.core.motion.zupt import ZuptParams

RESULT_RING_S = (
    20.0  # the window may stall this long (a modal dialog's first paint) and lose no row
)
WAKE_POLL_S = 0.05  # the worker looks for new samples at least this often, woken or not
JOIN_TIMEOUT_S = 5.0
POSITION_COLUMNS = ("pos_m_x", "pos_m_y", "pos_m_z")
COMPARED_POSITION_COLUMNS = ("cmp_pos_m_x", "cmp_pos_m_y", "cmp_pos_m_z")
TRAIL_COLUMNS = POSITION_COLUMNS + COMPARED_POSITION_COLUMNS  # what the 3D view's tails draw


def result_columns() -> tuple[str, ...]:
    """Every column a row of results carries: the plots' (``plot_table.all_columns``) and the
    compared engine's positions (the 3D view's second tail)."""
    return tuple(dict.fromkeys(all_columns() + TRAIL_COLUMNS))


@dataclass(frozen=True)
class Notice:
    """Something the worker wants the window to say: ``kind`` "pipeline" (the engine failed and
    tilt and heading replace it), "compare" (the compared engine failed and was dropped) or
    "error" (the worker itself stopped)."""

    kind: str
    text: str


@dataclass(frozen=True)
class NewestState:
    """The newest released sample's state, for the 3D view and the readouts (replaced whole
    after each step, so a reader in another thread never sees half of one).

    ``quat`` (4,) sensor→ENU, w x y z; ``pos_m`` (3,) ENU m from the shown origin; ``vel_mps``
    (3,) ENU m/s; ``acc_g`` / ``mag_gauss`` (3,) the newest valid reading (None before one);
    ``compared_quat`` (4,) the compared engine's newest attitude (None: none); ``time_s`` device
    s of that sample; ``seq`` the result ring's sequence number after it."""

    quat: np.ndarray
    pos_m: np.ndarray
    vel_mps: np.ndarray | None = None
    acc_g: np.ndarray | None = None
    mag_gauss: np.ndarray | None = None
    compared_quat: np.ndarray | None = None
    time_s: float | None = None
    seq: int = 0


class _Wake:
    """Reader listener: new samples (or the end) wake the session's worker; nothing else."""

    def __init__(self, event: threading.Event):
        self.event = event

    def on_block(self, block) -> None:
        self.event.set()

    def on_stop(self) -> None:
        self.event.set()


class _InReader:
    """Reader listener: each block is processed at once, in the reader's thread (``in_reader``)."""

    def __init__(self, session: "LiveSession"):
        self.session = session

    def on_block(self, block) -> None:
        self.session._timed_step()


class LiveSession:
    """Runs ``pipeline`` (``process(block) -> Results``) on ``source``'s samples in a worker thread.

    ``fallback()`` makes the pipeline that replaces a failing one (tilt and heading). Use as a
    context manager or ``start()`` / ``close()``; :meth:`step` runs one step in the caller's
    thread instead (tests, a headless tool).
    """

    def __init__(
        self,
        source,
        pipeline,
        zupt_params: ZuptParams | None = None,
        fallback=None,
        ring_s: float = RESULT_RING_S,
        in_reader: bool = False,
    ):
        """``in_reader``: process in the reader's thread, after the ring buffer has the block
        (one thread fewer to wake, so results come sooner on a busy machine; but a slow engine
        then delays the device's next read) instead of in a worker thread of its own."""
        if fallback is None:
            from imuscope.core.session.backend import TiltHeadingPipeline as fallback
        self.source = source
        self.lock = threading.RLock()  # held by each step and by every change from outside
        self._pipeline = pipeline
        self.zupt_params = zupt_params or ZuptParams()
        self._fallback = fallback
        self.comparison = None  # imuscope.core.session.live_comparison.LiveComparison, or None
        self.streamer = None  # imuscope.core.udp.stream.UdpStreamer, or None
        self.truth_wanted = (
            False  # evaluate the simulator's truth (~0.3 ms a step): a plot shows it
        )
        self.ring = ResultRing(int(ring_s * source.sample_rate_hz) + 16, result_columns())
        self.newest = NewestState(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))
        self.position_reset_seq = (
            0  # rows from here on are measured from the origin Reset position set
        )
        self.error: BaseException | None = None  # what stopped the worker, if anything did
        self.steps = 0  # processing steps that released samples
        self.worker_cpu_s = 0.0  # CPU time the worker thread has spent in steps (for the benchmark)
        self._released = ReleasedSamples()
        self._origin_enu = np.zeros(3)
        self._truth_offset: np.ndarray | None = (
            None  # moves the true position onto the estimate's start
        )
        self._pipeline_warned = False
        self._notices: collections.deque = collections.deque(maxlen=32)
        self._wake = threading.Event()
        self._stop = threading.Event()
        self.in_reader = bool(in_reader)
        self._listener = _InReader(self) if self.in_reader else _Wake(self._wake)
        # Not a daemon: a worker left running is a bug the test suite must see (conftest fails it).
        self._thread = threading.Thread(
            target=self._run, name="imuscope-live-session", daemon=False
        )
        self._started = False

    # --- lifecycle -------------------------------------------------------------------------
    def start(self) -> "LiveSession":
        """Start the worker and listen to the source's reader (start the source yourself)."""
        if self._stop.is_set():
            raise RuntimeError("a closed LiveSession cannot start again")
        if not self._started:
            self._started = True
            self.source.reader.add_listener(self._listener)
            if not self.in_reader:
                self._thread.start()
        return self

    @property
    def running(self) -> bool:
        """The worker runs (in_reader: the session listens to the reader)."""
        if self.in_reader:
            return self._started and not self._stop.is_set()
        return self._thread.is_alive()

    def close(self) -> None:
        """Stop the worker and wait for it; the source stays open (idempotent)."""
        self._stop.set()
        self._wake.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(JOIN_TIMEOUT_S)
        if self._started:
            self.source.reader.remove_listener(self._listener)

    def __enter__(self) -> "LiveSession":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _run(self) -> None:
        while not self._stop.is_set() and self.error is None:
            self._wake.wait(WAKE_POLL_S)
            self._wake.clear()  # a block arriving after this wakes the next wait at once
            if self._stop.is_set():
                break
            self._timed_step()

    def _timed_step(self) -> None:
        if self._stop.is_set() or self.error is not None:
            return
        started = time.thread_time()
        try:
            self.step()
        except Exception as exc:  # stored and said, never swallowed: the window shows it
            self.error = exc
            self._notices.append(
                Notice("error", f"Live processing stopped ({type(exc).__name__}: {exc})")
            )
        finally:
            self.worker_cpu_s += time.thread_time() - started

    # --- changes from the window -------------------------------------------------------------
    @property
    def pipeline(self):
        return self._pipeline

    def set_pipeline(self, pipeline, zupt_params: ZuptParams | None = None) -> None:
        """Process from the next step with ``pipeline`` (and the detector thresholds the plots
        compare with); samples the old one still held back are dropped with it."""
        with self.lock:
            self._pipeline = pipeline
            self.zupt_params = zupt_params or ZuptParams()
            self._released.forget()

    def set_comparison(self, comparison) -> None:
        """Run ``comparison`` (a LiveComparison, or None) beside the pipeline from the next step."""
        with self.lock:
            self.comparison = comparison
            if comparison is None:
                self.newest = replace(self.newest, compared_quat=None)

    def set_streamer(self, streamer) -> None:
        """Send each released sample to ``streamer`` (a UdpStreamer, or None) from the next step;
        once this returns, the old one is sent nothing more (it may be closed)."""
        with self.lock:
            self.streamer = streamer

    def set_data_interval_ms(self, interval_ms: float) -> None:
        """The device's data interval (``LiveSource.set_data_interval_ms``), between two steps.
        Hold ``lock`` around this and the :meth:`set_pipeline` that follows, so no step runs the
        new interval through the old pipeline."""
        with self.lock:
            self.source.set_data_interval_ms(interval_ms)

    def reset_position(self) -> int:
        """Positions start again at the origin (the pipeline's own reset, or an origin moved onto
        the newest position); the compared engine too. Returns the sequence number of the first
        row measured from the new origin (the 3D view's tail starts there)."""
        with self.lock:
            self._truth_offset = None  # the reference starts again where the estimate does
            reset = getattr(self._pipeline, "reset_position", None)
            if callable(reset):
                reset()
                self._origin_enu = np.zeros(3)
            else:
                self._origin_enu = self._origin_enu + np.asarray(self.newest.pos_m)
            if self.comparison is not None:
                self.comparison.reset_position()
            self.position_reset_seq = self.ring.total_rows
            return self.position_reset_seq

    # --- what the window reads ---------------------------------------------------------------
    def read_since(self, seq: int, limit: int | None = None) -> ResultRows:
        """The result rows numbered ``seq`` and later, the newest ``limit`` at most (thread-safe)."""
        return self.ring.read_since(seq, limit)

    def take_notices(self) -> list[Notice]:
        """What the worker wanted said since the last call, oldest first."""
        notices = []
        while self._notices:
            notices.append(self._notices.popleft())
        return notices

    # --- one step ----------------------------------------------------------------------------
    def step(self) -> int:
        """Pull what is new, process it and append the released samples' rows; their count."""
        with self.lock:
            pulled = self.source.pull()
            if not len(pulled):
                return 0
            results = self._process(pulled)
            self._feed_comparison(pulled)
            block = self._released.pair(pulled, results)
            if not len(block):
                return 0
            columns = display_columns(block, results, self.zupt_params)
            compared_quat = self._compared_columns(block, columns)
            pos = np.asarray(results.pos_m, dtype=float) - self._origin_enu
            for i, name in enumerate(POSITION_COLUMNS):
                columns[name] = pos[:, i]
            streamer = self.streamer
            if streamer is not None:  # what the window shows goes out, positions from its origin
                streamer.send(block, replace(results, pos_m=pos))
            if self.truth_wanted:
                self._add_truth(block, results, pos, columns)
            seq = self.ring.append(columns)
            self.newest = self._newest(block, results, pos, compared_quat, seq)
            self.steps += 1
            return len(block)

    def _process(self, block):
        try:
            return self._pipeline.process(block)
        except Exception as exc:  # an engine failing on the device's data: tilt and heading go on
            if not self._pipeline_warned:
                self._pipeline_warned = True
                self._notices.append(
                    Notice(
                        "pipeline",
                        f"Fusion pipeline failed ({type(exc).__name__}: {exc}); "
                        "showing tilt and heading only",
                    )
                )
            self._pipeline = self._fallback()
            self._released.forget()
            return self._pipeline.process(block)

    def _feed_comparison(self, pulled) -> None:
        comparison = self.comparison
        if comparison is None:
            return
        try:
            comparison.process(pulled)
        except Exception as exc:  # the compared engine failing must not stop the first
            self.comparison = None
            self._notices.append(
                Notice(
                    "compare", f"compare: {comparison.name} failed ({type(exc).__name__}: {exc})"
                )
            )

    def _compared_columns(self, block, columns: dict) -> np.ndarray | None:
        """The compared engine's attitude (dashed) and positions for the released samples, into
        ``columns``; its newest known attitude (the 3D view's outline) or the one before."""
        comparison = self.comparison
        if comparison is None:
            return None
        quat, pos = comparison.take(block.time_s)
        columns.update(compare_attitude_columns(len(block), quat))
        for i, name in enumerate(
            COMPARED_POSITION_COLUMNS
        ):  # Reset position resets its pipeline too
            columns[name] = pos[:, i]
        known = np.flatnonzero(np.isfinite(quat[:, 0]))
        return quat[known[-1]] if len(known) else self.newest.compared_quat

    def _add_truth(self, block, results, pos, columns: dict) -> None:
        truth = self.source.truth_at(block.time_s)
        if truth is None:  # a device without ground truth (a 1056, a replayed log)
            return
        quat_ref, pos_ref = truth
        if self._truth_offset is None:  # aligned where the estimate starts
            self._truth_offset = pos[0] - pos_ref[0]
        columns.update(
            reference_columns(len(block), results.quat, quat_ref, pos_ref + self._truth_offset)
        )

    def _newest(self, block, results, pos, compared_quat, seq: int) -> NewestState:
        before = self.newest
        acc, mag = before.acc_g, before.mag_gauss
        if block.acc_valid.any():
            acc = block.acc_g[np.flatnonzero(block.acc_valid)[-1]].copy()
        if block.mag_valid.any():
            mag = block.mag_gauss[np.flatnonzero(block.mag_valid)[-1]].copy()
        return NewestState(
            np.array(results.quat[-1], dtype=float),
            pos[-1].copy(),
            np.array(results.vel_mps[-1], dtype=float),
            acc,
            mag,
            compared_quat,
            float(block.time_s[-1]),
            seq,
        )
