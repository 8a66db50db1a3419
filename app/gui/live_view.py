"""The live view: a device opened, its samples through the live pipeline, drawn each frame.

A part of the window (``imuscope.app.gui.session``). It owns the live source's connection and its live
session (``imuscope.core.session.live_session``: the pipeline, the compared engine, the ground truth and
the UDP output run there, in a worker thread of its own), the plot and trail buffers, Zero gyro,
the advice it gives from the newest data (``live_advice``: the foot-mounted detector, an
uncalibrated compass) and what an unplugged device shows. Each display frame the window calls :meth:`frame`: it pulls
the result rows new since the last frame, appends them to the plot and trail buffers and moves
the plots and the 3D scene; it processes nothing (never one Qt signal per sample).
A log played as a live stream is the ``replay://`` device (``imuscope.core.devices.replay``), through the
same session.
"""

from __future__ import annotations

import time

import numpy as np
from pyqtgraph.Qt import QtCore

from imuscope.core.session import backend
from imuscope.core.session.buffers import RollingColumns
from imuscope.core.session.live_session import TRAIL_COLUMNS, LiveSession
from imuscope.core.session.live_source import LiveSource
from imuscope.core.session.plot_table import all_columns
from imuscope.app.gui.live_advice import LiveAdvice
from imuscope.app.gui.plot_timing import (
    MAX_PLOTS_PER_FRAME,
    PLOT_REDRAWS_PER_S,
    PLOTS_PER_FRAME,
    READOUT_INTERVAL_S,
    Y_FIT_INTERVAL_S,
)
from imuscope.core.devices.usb.choice import is_1056_url
from imuscope.core.errors import ImuscopeError
from imuscope.core.timebase import silence_s
from imuscope.core.motion.zupt import ZuptParams

LIVE_IN_READER_THREAD = (
    False  # the live pipeline in a worker of its own: a slow engine never delays a read
)
PRESENT_WAIT_S = (
    0.1  # a frame not presented by then (a hidden 3D view) no longer holds the drawing back
)


def zupt_params(profile, preset: str) -> ZuptParams:
    """The stationary detector's thresholds for ``profile`` with the ZUPT menu's ``preset``."""
    return ZuptParams.from_profile(backend.zupt_profile(profile, preset))


class LivePart(QtCore.QObject):
    """A live device on screen: connect, process, draw, advise, disconnect."""

    connected = QtCore.Signal(str)  # the URL now live
    disconnected = QtCore.Signal()
    about_to_disconnect = QtCore.Signal()  # a recording in progress is stopped first
    preset_wanted = QtCore.Signal(str)  # the advice's button: use this stationary-detector preset

    def __init__(self, session, parent_widget, scene, plots, compare, is_minimised):
        """``compare``: the LiveComparePart; ``is_minimised()``: whether the window is (plots cost nothing then)."""
        super().__init__(parent_widget)
        self.session, self.scene, self.plots, self.compare = session, scene, plots, compare
        self._is_minimised = is_minimised
        self.zupt_params = ZuptParams()  # the detector thresholds the live plots compare with
        self.display_paused = (
            False  # the plots and the 3D view hold still (Space); the data goes on
        )
        self.trail_buffer: RollingColumns | None = None
        self.last = {
            "quat": np.array([1.0, 0, 0, 0]),
            "pos": np.zeros(3),
            "acc": None,
            "mag": None,
            "vel": None,
        }
        self._next_seq = 0  # the live session's first result row not pulled yet
        self._trail_from_seq = (
            0  # rows before this were measured from the origin before Reset position
        )
        self._last_y_fit = 0.0
        self._plot_credit = (
            0.0  # plot redraws due (PLOT_REDRAWS_PER_S × the time since the last frame)
        )
        self._last_frame_s: float | None = None
        self._drawn_at_s: float | None = (
            None  # monotonic s of a drawing the 3D view has not presented yet
        )
        self._pending_arrival: float | None = (
            None  # host s the newest drawn block arrived in the reader
        )
        self._profile_generation = 0  # which of the live source's attach profiles the pipeline uses
        self._showing_disconnect = False
        self._awaiting_gyro_zero = False  # Zero gyro was pressed; its outcome is not shown yet
        # the foot-preset and compass advice; its compass_wizard: a callable opening the wizard
        self.advice = LiveAdvice(session, lambda: self.preset_wanted.emit("foot"))
        self.make_buffers()

    @property
    def settings(self):
        return self.session.settings

    @property
    def pipeline(self):
        """The live pipeline the live session runs (None while not live)."""
        live_session = self.session.live_session
        return None if live_session is None else live_session.pipeline

    def make_buffers(self, rate_hz: float = 250.0) -> None:
        """The plots' and the 3D trail's fixed-size buffers, for the plot window and the tail."""
        settings = self.settings
        capacity = int(settings.plot_window_s * rate_hz * 1.1) + 16
        self.session.plot_buffer = RollingColumns(capacity, all_columns())
        trail_capacity = int(max(settings.trail_s, 1.0) * rate_hz * 1.1) + 16
        self.trail_buffer = RollingColumns(
            trail_capacity, TRAIL_COLUMNS
        )  # and the compared engine's

    # --- connecting -------------------------------------------------------------------------
    def connect_device(self, url: str, interval_ms: float) -> bool:
        """Open ``url`` and show it live; a failure is shown in the banner and returns False."""
        session = self.session
        self.disconnect_device()
        try:
            source = LiveSource(url)
            source.set_data_interval_ms(float(interval_ms))
            source.start()
        except (ImuscopeError, OSError, ValueError) as exc:
            session.banner.show_message(f"Cannot open {url}: {exc}", "error")
            self.disconnected.emit()
            return False
        session.live = source
        session.mode = "live"
        self.compare.forget()  # a new connection compares nothing until asked
        self.pause_display(False)
        self._showing_disconnect = False
        self.advice.restart()
        self._awaiting_gyro_zero = False
        self._profile_generation = 0
        self.make_buffers(source.sample_rate_hz)
        self._next_seq = self._trail_from_seq = 0
        self._drawn_at_s = self._last_frame_s = None
        live_session = LiveSession(
            source, self.new_pipeline(), self.zupt_params, in_reader=LIVE_IN_READER_THREAD
        )
        live_session.set_streamer(session.udp_streamer)
        session.live_session = live_session.start()
        self.plots.begin_live(self.settings.plot_window_s)
        self.plots.set_truth_available(
            source.has_truth
        )  # the simulator: errors against its truth, live
        self.settings.last_device = url
        if is_1056_url(url) and session.banner.kind == "info":
            session.banner.hide()
        self.connected.emit(url)
        return True

    def disconnect_device(self) -> None:
        session = self.session
        if session.live is None:
            return
        self.about_to_disconnect.emit()
        live, session.live = session.live, None
        live_session, session.live_session = session.live_session, None
        if live_session is not None:
            live_session.close()  # the worker first: it reads the source
        live.close()
        if self._awaiting_gyro_zero:  # its outcome will not come
            self._awaiting_gyro_zero = False
            session.status.clearMessage()
        if session.mode == "live":
            session.mode = "idle"
        self.compare.comparison = None
        self.scene.set_compare_trail(None)
        self.scene.set_compare_pose(None)
        self.pause_display(False)
        self.disconnected.emit()

    # --- the pipeline -----------------------------------------------------------------------
    def new_pipeline(self):
        """The live pipeline on the settings in use (and the compared engine restarted with it);
        ``zupt_params`` follows. Hand it to the live session (:meth:`_use_new_pipeline`)."""
        session, live = self.session, self.session.live
        profile = live.attach.profile_header if live is not None else None
        self.zupt_params = ZuptParams()
        try:
            self.zupt_params = zupt_params(profile, session.zupt_spec())
            pipeline = backend.make_live_pipeline(
                session.engine_spec(offline=False),
                self.settings.zupt,
                profile,
                session.zupt_spec(),
                live.event_interval_s if live is not None else None,
                live_kind=session.live_kind,
            )
            self.compare.restart()  # the compared engine starts with it, on the same settings
            return pipeline
        except Exception as exc:
            session.banner.show_message(
                f"Engine {session.engine_spec(offline=False)!r} cannot run live: {exc}; "
                "showing tilt and heading only",
                "warning",
            )
            return backend.TiltHeadingPipeline()

    def _use_new_pipeline(self) -> None:
        """A new pipeline (and compared engine) in the live session, from one step to the next."""
        live_session = self.session.live_session
        if live_session is None:
            return
        with live_session.lock:
            live_session.set_pipeline(self.new_pipeline(), self.zupt_params)

    def restart_pipeline(self) -> None:
        if self.session.mode == "live":
            self._use_new_pipeline()

    def _show_notices(self, live_session) -> None:
        """What the worker said: an engine that failed (replaced), a compared one (dropped)."""
        for notice in live_session.take_notices():
            if notice.kind == "compare":
                self.compare.failed(notice.text)
            else:
                self.session.banner.show_message(
                    notice.text, "error" if notice.kind == "error" else "warning"
                )

    # --- each frame -------------------------------------------------------------------------
    def frame(self) -> None:
        session = self.session
        live, live_session = session.live, session.live_session
        if live is None or live_session is None:
            return
        live_session.truth_wanted = self._truth_shown()
        self._show_notices(live_session)
        plot_buffer = session.plot_buffer
        rows = live_session.read_since(self._next_seq, limit=plot_buffer.capacity)
        self._next_seq = rows.next_seq
        if not len(rows):
            return
        # a replug shows as a gap, not a line (at a 1 s data interval, the next second is no gap)
        plot_buffer.append_rows(rows, break_gaps_s=silence_s(live.event_interval_s))
        self.trail_buffer.append_rows(rows.since(self._trail_from_seq))
        newest = live_session.newest
        last = self.last
        last["quat"], last["pos"], last["vel"] = newest.quat, newest.pos_m, newest.vel_mps
        last["acc"], last["mag"] = newest.acc_g, newest.mag_gauss
        self.compare.newest_quat = newest.compared_quat
        if self.display_paused:
            return  # the buffers, the pipeline and any recording stay current; the screen holds
        now = time.monotonic()
        if (
            self._drawn_at_s is not None
            and now - self._drawn_at_s < PRESENT_WAIT_S
            and self.scene.isExposed()
        ):
            return  # the last drawing is not on screen yet (a busy CPU): draw once it is, not twice
        self._drawn_at_s = now

        time_s = plot_buffer.time()
        end = float(time_s[-1])
        # A few plots per frame, in turn: each frame repaints part of the panel, each plot still
        # scrolls at PLOT_REDRAWS_PER_S / plots ≈ 11 Hz (PLOTS_PER_FRAME at 60 frames/s, up to
        # MAX_PLOTS_PER_FRAME when frames come slower). A closed or minimised plot dock costs nothing.
        plots_shown = self.plots.isVisible() and not self._is_minimised()
        if plots_shown:
            redrawn = self.plots.update_live(plot_buffer, self._plots_due(now))
            self.plots.shift_markers(end, redrawn)
            self.plots.show_values(
                lambda name: float(plot_buffer.column(name)[-1]), redrawn, READOUT_INTERVAL_S
            )
        if plots_shown and now - self._last_y_fit >= Y_FIT_INTERVAL_S:
            self._last_y_fit = now
            self.plots.fit_y_ranges(
                time_s, plot_buffer.column, end - self.settings.plot_window_s, end
            )
        self.scene.set_pose(last["quat"], last["pos"])
        self.scene.set_vectors(last["acc"], last["mag"], last["vel"])
        trail = self.trail_positions()
        self.scene.set_trail(self.trail_buffer.time(), trail, self.settings.trail_s, end)
        self.compare.show(self.trail_buffer)
        arrival = live.arrivals.arrival_of(float(rows.time_s[-1]))
        if arrival is not None and self._pending_arrival is None:
            self._pending_arrival = arrival

    def _plots_due(self, now: float) -> int:
        """How many plots to redraw this frame: PLOT_REDRAWS_PER_S over the time since the last."""
        elapsed = (
            PLOTS_PER_FRAME / PLOT_REDRAWS_PER_S
            if self._last_frame_s is None
            else now - self._last_frame_s
        )
        self._last_frame_s = now
        # capped: a frame that came late redraws a few more plots, never all of them (each costs
        # ~1 ms; redrawing all on a starved CPU would make the next frame later still)
        self._plot_credit = min(
            self._plot_credit + elapsed * PLOT_REDRAWS_PER_S, float(MAX_PLOTS_PER_FRAME)
        )
        due = int(self._plot_credit)
        self._plot_credit -= due
        return due

    def frame_presented(self) -> float | None:
        """The 3D view presented a frame: host monotonic s of the newest block drawn since the
        last call (for the delay figure); the next frame may draw again."""
        self._drawn_at_s = None
        arrival, self._pending_arrival = self._pending_arrival, None
        return arrival

    def trail_positions(self) -> np.ndarray:
        """(N, 3) m ENU: the tail's positions on screen."""
        return np.column_stack([self.trail_buffer.column(f"pos_m_{a}") for a in "xyz"])

    def _truth_shown(self) -> bool:
        """Whether a shown plot draws the live truth (its evaluation costs ~0.3 ms a frame)."""
        return "truth" in self.plots.shown_keys or "pos" in self.plots.shown_keys

    def pause_display(self, paused: bool) -> None:
        """Hold the plots and the 3D view still to look at them (Space); the device, the
        pipeline and any recording go on, and resuming shows the present at once."""
        self.display_paused = bool(paused) and self.session.mode == "live"
        if self.display_paused:
            self.session.banner.show_message(
                "Display paused: the device, the fusion and any recording go on. Space resumes.",
                "info",
                topic="display-paused",
            )
        else:
            self.session.banner.retract("display-paused")

    def reset_position(self) -> None:
        """Positions (and the compared engine's, and the truth's alignment) from the origin again;
        the tail starts afresh with the first row measured from it."""
        live_session = self.session.live_session
        if live_session is None:
            return
        self._trail_from_seq = live_session.reset_position()
        self.last["pos"] = np.zeros(3)
        self.trail_buffer.clear()

    def set_data_interval_ms(self, interval_ms: float) -> None:
        live = self.session.live
        if live is None:
            return
        live_session = self.session.live_session
        with live_session.lock:  # no step runs the new interval through the old pipeline
            try:
                live_session.set_data_interval_ms(interval_ms)
            except (ImuscopeError, ValueError) as exc:
                self.session.banner.show_message(f"Cannot set the data interval: {exc}", "error")
                return
            # the engines and the stationary detector size their windows from the first interval
            self._use_new_pipeline()

    # --- Zero gyro --------------------------------------------------------------------------
    def zero_gyro(self) -> None:
        session = self.session
        if session.live is None:
            session.banner.show_message("Zero gyro needs a live device (not a replay).", "warning")
            return
        try:
            session.live.device.zero_gyro()
        except NotImplementedError as exc:
            session.banner.show_message(str(exc), "warning")
            return
        except ImuscopeError as exc:
            session.banner.show_message(f"Zero gyro failed: {exc}", "error")
            return
        self._awaiting_gyro_zero = True
        session.status.showMessage("Zeroing the gyro: keep the board still…")

    def _show_gyro_zero_outcome(self) -> None:
        """Once the device has finished zeroing: the new offsets, or why it refused (it keeps the
        old offsets when the board moved during the 2 s)."""
        session, live = self.session, self.session.live
        status, reason = getattr(live.device, "gyro_zero_status", ("done", ""))
        if status == "zeroing":
            return
        self._awaiting_gyro_zero = False
        if status == "refused":
            session.status.clearMessage()
            session.banner.show_message(
                f"{reason[:1].upper()}{reason[1:]}. Keep the board still and try again.",
                "warning",
                topic="gyro-zero",
            )
            return
        session.banner.retract("gyro-zero")
        offsets = live.device.info.calibration.get("host", {}).get("gyro_offsets_dps")
        detail = f": offsets {', '.join(f'{v:+.3f}' for v in offsets)} °/s" if offsets else ""
        # the recorder starts its next file where the new offsets begin (imuscope.core.session.recorder)
        recording = (
            "; the recording goes on in a new file with them" if live.recorder is not None else ""
        )
        session.status.showMessage(f"Gyro zeroed{detail}{recording}", 8000)

    # --- twice a second ---------------------------------------------------------------------
    def tick(self, device_label) -> None:
        """The status timer's look at the device: attach and detach, advice, Zero gyro's
        outcome, a reader that stopped (``device_label`` says a detached device)."""
        live = self.session.live
        if live is None:
            return
        self._follow_attach(live, device_label)
        self.advice.check()
        if self._awaiting_gyro_zero:
            self._show_gyro_zero_outcome()
        reader = live.reader
        worker_error = (
            self.session.live_session.error if self.session.live_session is not None else None
        )
        if worker_error is not None:
            self.session.banner.show_message(f"Live processing stopped: {worker_error}", "error")
            self.disconnect_device()
        elif reader.error is not None:
            self.session.banner.show_message(f"Device stopped: {reader.error}", "error")
            self.disconnect_device()
        elif reader.finished.is_set():
            self.session.status.showMessage("The device stream ended.", 5000)
            self.disconnect_device()

    def _follow_attach(self, live, device_label) -> None:
        """Show an unplugged device and rebuild the live pipeline once the profile is known."""
        banner = self.session.banner
        if live.disconnected:
            if not self._showing_disconnect:
                self._showing_disconnect = True
                recording = (
                    " Recording continues when it comes back." if live.recorder is not None else ""
                )
                banner.show_message(
                    f"{live.device.info.name} disconnected — waiting for it to be "
                    f"plugged in again.{recording}",
                    "warning",
                )
            device_label.setText(
                f"{live.device.info.name} · serial {live.device.info.serial or '?'} · disconnected"
            )
        elif self._showing_disconnect:
            self._showing_disconnect = False
            banner.hide()
            self.session.status.showMessage("Device reconnected; settings re-applied.", 5000)
        if live.attach.generation != self._profile_generation:
            self._profile_generation = live.attach.generation
            for problem in live.attach.profile_problems:
                banner.show_message(problem, "warning")
            self._use_new_pipeline()
