"""A live device as the window sees it: reader thread → ring buffer, pulled at display rate.

Qt-free. The reader thread fans blocks out to the :class:`~imuscope.core.session.ringbuffer.SampleRing`, an
arrival clock (host time each block arrived, for the latency figure) and, while recording, a
:class:`~imuscope.core.session.recorder.Recorder` behind a lock so that stopping a recording never races a write.

The data interval is the vendor's: :meth:`LiveSource.pull` (what the plots, the 3D view and the
live pipeline get) groups the stream into events at the chosen interval, averaged as the vendor
library does (``imuscope.core.devices.interval``). The ring, the wizards that read it and the recorder
keep every raw sample (compass latency, for one, is counted in 4 ms samples).
"""

from __future__ import annotations

import collections
import functools
import threading
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np

from imuscope.core.devices import open_device
from imuscope.core.devices.interval import (
    FASTEST_INTERVAL_MS,
    DataIntervalAverager,
    DataIntervalError,
    validate_interval_ms,
)
from imuscope.core.session.reader import ReaderThread
from imuscope.core.session.ringbuffer import SampleRing
from imuscope.core.samples import SampleBlock

RING_SECONDS = 600.0  # the live buffer: what "Save the last 10 minutes" writes (~12 MB at 250 Hz)
BUFFER_NAME = f"the last {RING_SECONDS / 60:g} minutes"


class ArrivalClock:
    """Listener remembering when (host monotonic s) each block's last sample arrived."""

    def __init__(self, keep: int = 512):
        self._arrivals: collections.deque = collections.deque(maxlen=keep)
        self._lock = threading.Lock()

    def on_block(self, block: SampleBlock) -> None:
        if len(block):
            with self._lock:
                self._arrivals.append((float(block.time_s[-1]), time.monotonic()))

    def arrival_of(self, sample_time_s: float) -> float | None:
        """Host arrival time of the block ending at ``sample_time_s`` (None when unknown)."""
        with self._lock:
            for block_end_s, arrived in reversed(self._arrivals):
                if block_end_s <= sample_time_s + 1e-9:
                    return arrived
        return None


def automatic_recording_path(folder, when: datetime | None = None, suffix: str = "") -> Path:
    """``folder/imuscope-YYYYMMDD-HHMMSS<suffix>.csv`` (``when``, default now), with -2, -3…
    when that name is taken."""
    folder = Path(folder)
    stamp = (when or datetime.now()).strftime("%Y%m%d-%H%M%S") + suffix
    path = folder / f"imuscope-{stamp}.csv"
    counter = 2
    while path.exists():
        path = folder / f"imuscope-{stamp}-{counter}.csv"
        counter += 1
    return path


class CorrectionsEpoch:
    """Listener: how many samples the ring had received when the device's corrections last
    changed. The "calibration" event comes before the first block carrying the new ones, so a log
    cut from the ring from there on is described by one header."""

    def __init__(self, ring: SampleRing):
        self.ring = ring
        self.first_sample = 0

    def on_block(self, block) -> None:
        pass

    def on_event(self, event) -> None:
        if event.kind == "calibration":
            self.first_sample = self.ring.total_samples


class LockedRecorder:
    """A Recorder listener whose close() waits for any write in progress.

    When the device announces new corrections (a "calibration" event, dispatched before the
    first block that carries them) the recorder goes on in its next file under ``header_now()``.
    """

    def __init__(self, recorder, header_now):
        self.recorder = recorder
        self.header_now = header_now
        self._lock = threading.Lock()

    def on_block(self, block):
        with self._lock:
            self.recorder.on_block(block)

    def on_event(self, event):
        with self._lock:
            if event.kind == "calibration":
                self.recorder.continue_in_new_file(
                    self.header_now(), "the device's corrections changed"
                )
            else:
                self.recorder.on_event(event)

    def continue_in_new_file(self, reason: str) -> None:
        with self._lock:
            self.recorder.continue_in_new_file(self.header_now(), reason)

    def on_stop(self):
        self.close()

    def close(self):
        with self._lock:
            self.recorder.close()


class AttachWatcher:
    """Listener: applies the device's profile on every attach and tracks the connection state.

    Runs in the reader thread. On "connected" it loads the profile of the attached serial and
    applies what the device can hold (``imuscope.core.calibration.profiles.apply_to_device``); ``profile_header`` is
    then what processing must still apply (the pipeline's profile, and the recording header).
    A "disconnected" event marks the source as waiting for a replug; "reconnected" clears it
    (the driver re-applies its host-side settings itself).
    """

    def __init__(self, device):
        self.device = device
        self.state = "connecting"  # connecting | connected | disconnected
        self.profile_header: dict | None = None
        self.profile_problems: list[str] = []
        self.generation = 0  # bumps whenever profile_header changes, so the GUI can follow
        self._applied: list[
            str
        ] = []  # what the profile last put on the device (imuscope.core.calibration.profiles.apply_to_device)
        # Held while a profile is applied: the settings it requests may take effect on the reader
        # thread before profile_header is set, and a recording's next header must see both.
        self.lock = threading.Lock()

    def on_block(self, block) -> None:
        pass

    def on_event(self, event) -> None:
        if event.kind == "connected":
            self.state = "connected"
            self._apply_profile()
        elif event.kind == "disconnected":
            self.state = "disconnected"
        elif event.kind == "reconnected":
            self.state = "connected"

    @property
    def profile_serial(self) -> str:
        """The name of the profile this device loads (and a wizard on it must save into)."""
        return str(self.device.info.serial or "unknown")

    def reapply(self) -> None:
        """Load and apply the profile again now (a wizard has just saved it), as an attach would."""
        self._apply_profile()

    def _apply_profile(self) -> None:
        from imuscope.core.calibration.profiles import apply_to_device, load_profile

        with self.lock:
            profile = load_profile(self.profile_serial)
            applied = apply_to_device(profile, self.device, self._applied)
            self._applied = applied
            # a udp:// device's key file that others can read is said with the profile's problems
            key_warnings = getattr(getattr(self.device, "key", None), "warnings", ())
            self.profile_problems = list(profile.problems) + list(key_warnings)
            self.profile_header = profile.as_header(applied)
            self.generation += 1

    def current_profile_header(self) -> dict | None:
        """``profile_header``, never in the middle of applying a profile."""
        with self.lock:
            return self.profile_header


class LiveSource:
    """Open ``url``, start reading; :meth:`pull` returns the samples new since the last call."""

    def __init__(self, url: str):
        self.url = url
        self.device = open_device(url)
        self.ring = SampleRing(int(RING_SECONDS * self.sample_rate_hz) + 1)
        self.arrivals = ArrivalClock()
        self.reader = ReaderThread(self.device)
        self.reader.add_listener(self.ring)
        self.reader.add_listener(self.arrivals)
        self.attach = AttachWatcher(self.device)
        self.reader.add_listener(self.attach)
        self.corrections_epoch = CorrectionsEpoch(self.ring)
        self.reader.add_listener(self.corrections_epoch)
        self._cursor = 0
        self._recording: LockedRecorder | None = None
        self._time_limit = None  # a DeviceTimeLimit in front of a recording of a set time
        self._grouping = self._averager()  # the data interval, applied by pull()
        self._events_pulled = 0
        self._rate_mark = (time.monotonic(), 0)
        self.achieved_rate_hz = 0.0

    def start(self) -> "LiveSource":
        self.reader.start()
        return self

    def set_data_interval_ms(self, interval_ms: float) -> None:
        """Set the device's data interval (DataIntervalError if the 1056 would refuse it); what
        :meth:`pull` returns follows from the next call."""
        self.device.set_data_interval_ms(interval_ms)
        self._grouping = self._averager()

    def _averager(self) -> DataIntervalAverager:
        info = self.device.info
        try:
            interval_ms = validate_interval_ms(info.data_interval_ms)
        except (
            DataIntervalError
        ):  # a backend's native interval that no 1056 has (a 10 ms simulator)
            interval_ms = FASTEST_INTERVAL_MS  # → every sample
        return DataIntervalAverager(interval_ms, info.sample_interval_ms)

    @property
    def sample_rate_hz(self) -> float:
        """The device's native samples per second: an upper bound on the events :meth:`pull`
        returns, whatever data interval is chosen (buffers are sized by it)."""
        return 1000.0 / max(self.device.info.sample_interval_ms, 1.0)

    @property
    def event_interval_s(self) -> float:
        """Interval between the events :meth:`pull` returns, s (the data interval, at least the
        native sample interval)."""
        averager = self._grouping
        return max(averager.interval_ms, averager.sample_interval_ms) / 1000.0

    def pull(self) -> SampleBlock:
        """The events completed since the last call, at the device's data interval."""
        block, self._cursor = self.ring.read_new(self._cursor)
        events = self._grouping.process(block)
        self._events_pulled += len(events)
        return events

    def update_rate(self) -> float:
        """Events per second pulled since the previous call (for the status bar)."""
        now, total = time.monotonic(), self._events_pulled
        then, before = self._rate_mark
        if now - then >= 0.5:
            self.achieved_rate_hz = (total - before) / (now - then)
            self._rate_mark = (now, total)
        return self.achieved_rate_hz

    @property
    def disconnected(self) -> bool:
        """True while the device is unplugged (the driver waits for it to come back)."""
        return self.attach.state == "disconnected"

    @property
    def nominal_rate_hz(self) -> float:
        info = self.device.info
        return 1000.0 / max(info.data_interval_ms or 0.0, info.sample_interval_ms, 1e-3)

    # --- recording -------------------------------------------------------------------------
    @property
    def recorder(self):
        return None if self._recording is None else self._recording.recorder

    def start_recording(self, folder: Path, extra_header: dict | None = None) -> Path:
        """Record into ``folder`` under an automatic name (see :func:`automatic_recording_path`)."""
        return self.record_to(automatic_recording_path(folder), extra_header)

    def record_to(
        self,
        path,
        extra_header: dict | None = None,
        new_file_on_reconnect: bool = False,
        seconds: float | None = None,
    ) -> Path:
        """Start writing the stream to ``path`` (CSV v1; ``.csv.gz`` compresses); after a replug
        continue in the same file or, with ``new_file_on_reconnect``, in ``name-2.csv``…
        ``seconds``: write exactly that much device time, then ``recording_complete`` is True
        (the window then stops the recording)."""
        from imuscope.core.session.reader import DeviceTimeLimit
        from imuscope.core.session.recorder import Recorder

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        # A setting just requested (the profile on attach, a wizard's result) takes effect with the
        # device's next read; the header must describe the corrections in the samples it gets.
        if self.reader.running:
            self.device.wait_for_settings(timeout_s=1.0)
        extra = dict(extra_header or {})
        if seconds is not None:
            extra["planned_duration_s"] = float(seconds)
        header_now = functools.partial(self.log_header, extra)
        recorder = Recorder(
            path, header_now(), new_file_on_reconnect=new_file_on_reconnect, markers=True
        )
        self._recording = LockedRecorder(recorder, header_now)
        self._time_limit = None if seconds is None else DeviceTimeLimit(self._recording, seconds)
        self.reader.add_listener(self._time_limit or self._recording)
        return path

    @property
    def recording_complete(self) -> bool:
        """A recording of a set time has all its samples."""
        return self._time_limit is not None and self._time_limit.done.is_set()

    @property
    def planned_recording_s(self) -> float | None:
        return None if self._time_limit is None else self._time_limit.seconds

    def log_header(self, extra: dict | None = None) -> dict:
        """The header a recording of this device starts with now: the device's info (the
        corrections in force), the profile processing must still apply, and ``extra``."""
        from imuscope.core.session.recorder import log_header

        return log_header(
            self.device.info.header(),
            {"profile": self.attach.current_profile_header(), **(extra or {})},
        )

    def buffered_log(self, extra_header: dict | None = None) -> tuple[SampleBlock, dict]:
        """What the ring still holds, as a log one could have recorded: every raw sample of the
        last RING_SECONDS since the corrections last changed, the simulator's ground truth
        where it has one, and the header a recording started then would carry."""
        block, _ = self.ring.read_new(self.corrections_epoch.first_sample)
        truth = self.truth_at(block.time_s)
        if truth is not None:
            block.true_quat, block.true_pos_m = truth
        began = datetime.now(timezone.utc) - timedelta(
            seconds=block.duration_s if len(block) else 0.0
        )
        extra = {
            **(extra_header or {}),
            "recorded_at": began.isoformat(timespec="seconds"),
            "saved_from_live_buffer_s": round(block.duration_s, 3) if len(block) else 0.0,
        }
        return block, self.log_header(extra)

    def reapply_profile(self) -> bool:
        """Load and apply the device's profile again now (a wizard saved it), as an attach would.

        A recording in progress goes on in its next file under a header that says so: from the
        first sample the new corrections apply to (the device announces them), or at once when
        only what processing applies changed (compass latency, say). True if anything changed.
        """
        host_before = self.device.info.calibration.get("host")
        profile_before = self.attach.current_profile_header()
        self.attach.reapply()
        self.device.wait_for_settings(timeout_s=1.0)
        device_changed = self.device.info.calibration.get("host") != host_before
        profile_changed = self.attach.current_profile_header() != profile_before
        recording = self._recording
        if recording is not None and profile_changed and not device_changed:
            recording.continue_in_new_file("the device's profile changed")
        return device_changed or profile_changed

    @property
    def has_truth(self) -> bool:
        return getattr(self.device, "simulator", None) is not None

    def truth_at(self, time_s: np.ndarray):
        """The simulator's ground truth (quaternion (N, 4), position (N, 3) m) at device times
        ``time_s`` (also when it runs behind the USB driver: same clock); None for a device that
        has none (a 1056, a replayed log). Its trajectories are closed-form, so any time can be
        asked for."""
        simulator = getattr(self.device, "simulator", None)
        if simulator is None or not len(time_s):
            return None
        truth = simulator.trajectory.evaluate(np.asarray(time_s, dtype=float))
        return truth.quat, truth.pos_m

    def add_marker(self) -> int | None:
        """Mark the next sample recorded; its number, or None when not recording."""
        recorder = self.recorder
        return None if recorder is None or not recorder.recording else recorder.add_marker()

    def stop_recording(self):
        """Stop and close the recording; returns the Recorder (for its path and error)."""
        recording, self._recording = self._recording, None
        limit, self._time_limit = self._time_limit, None
        if recording is None:
            return None
        self.reader.remove_listener(
            limit or recording
        )  # calls on_stop → close, after any write finishes
        return recording.recorder

    def close(self) -> None:
        self.stop_recording()
        self.reader.stop(timeout_s=2.0)
        self.device.close()
