"""Replaying logs: opening, background processing, the transport and its one time cursor.

A part of the window (``imuscope.app.gui.session``). A log is read and processed by a worker
(``imuscope.app.gui.workers``, cancellable progress in the status bar); the transport then moves one
time cursor (:class:`imuscope.app.gui.transport.PlaybackClock`, ``Session.clock``) shared by the plots
and the 3D view. Changing the engine or the ZUPT detector reprocesses in the background; the
compare box's second trajectory is :class:`imuscope.app.gui.replay_compare.ReplayComparePart`'s.
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path

import numpy as np
from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.compare_choices import (
    DEFAULTS_TRAIL,  # noqa: F401
    LOG_TRAIL,  # noqa: F401
    REFERENCE_TRAIL,  # noqa: F401
    offered_by_the_log,  # noqa: F401
)
from imuscope.core.session.display_frame import display_columns
from imuscope.app.gui.live_advice import offer_foot_preset
from imuscope.app.gui.live_view import zupt_params
from imuscope.app.gui.plot_timing import READOUT_INTERVAL_S, Y_FIT_INTERVAL_S
from imuscope.app.gui.transport import TransportBar
from imuscope.app.gui.workers import LoadedLog, LoadLogJob, ProcessJob
from imuscope.core.params import spec_name
from imuscope.core.fusion.registry import DEFAULT_DEAD_RECKONING
from imuscope.app.gui.auto_detector import say_mounting
from imuscope.app.gui.uncertainty_view import PositionBands, position_sd

LOG_PATTERNS = (
    "Logs (*.csv *.csv.gz *.txt *.mat *.hdf5 *.h5 *.npz *.zip *.bag *.db3 *.mcap);;All files (*)"
)


def carried_settings(loaded: LoadedLog) -> list[str]:
    """What the log was processed with that is not the default (engine, ZUPT, detector), in words."""
    from imuscope.app.gui.window_layout import ZUPT_PRESET_LABELS

    carried = []
    engine = spec_name(loaded.engine)
    if engine != "default" and not (
        loaded.mounting is not None
        and spec_name(loaded.zupt_preset) == "auto"
        and engine == DEFAULT_DEAD_RECKONING
        and loaded.engine == engine
    ):
        carried.append(
            f"engine {loaded.engine}"
        )  # (the INS the auto default runs is no choice carried over)
    if not loaded.zupt:
        carried.append("no ZUPT")
    elif spec_name(loaded.zupt_preset) not in ("auto", "hand"):
        carried.append(
            ZUPT_PRESET_LABELS.get(spec_name(loaded.zupt_preset), loaded.zupt_preset).lower()
        )
    elif loaded.zupt_preset == "hand":
        carried.append(ZUPT_PRESET_LABELS["hand"].lower())
    elif loaded.zupt_preset != "auto":
        carried.append(f"detector thresholds {loaded.zupt_preset}")
    return carried


class ReplayPart(QtCore.QObject):
    """Open, process, play and seek loaded logs; owns the transport, the list of logs
    (``log_choice``) and the loading progress (``progress``, ``cancel_button``)."""

    log_loaded = QtCore.Signal(object)  # LoadedLog, after processing finished
    load_failed = QtCore.Signal(str)
    about_to_show = QtCore.Signal(
        object
    )  # LoadedLog: a processed log is about to replace what is on screen
    left = QtCore.Signal()  # no log on screen any more
    reprocessed = QtCore.Signal()  # the loaded log was processed again (engine, detector)
    preset_wanted = QtCore.Signal(str)  # the advice's button: use this stationary-detector preset
    engine_wanted = QtCore.Signal(str)  # the carried-settings banner's button: use this engine
    zupt_wanted = QtCore.Signal(bool)  # … and zero-velocity updates on

    def __init__(self, session, parent_widget, scene, plots, compare):
        """``compare``: the ReplayComparePart."""
        super().__init__(parent_widget)
        self.session, self.scene, self.plots, self.compare = session, scene, plots, compare
        self._load_job: LoadLogJob | ProcessJob | None = None
        self._last_shown_position: float | None = None
        self.replay_sd = (
            None  # the loaded log's position σ (n, 3, m ENU), when its engine gives one
        )
        self._last_y_fit = 0.0
        self._last_frame_wall = time.monotonic()
        self.transport = TransportBar()
        for button in (
            self.transport.back_button,
            self.transport.play_button,
            self.transport.forward_button,
        ):
            button.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        self.log_choice = QtWidgets.QComboBox(toolTip="Loaded logs (drop more files to add)")
        self.log_choice.setMinimumWidth(160)
        self.log_choice.activated.connect(lambda i: self.open_files([self.log_choice.itemData(i)]))
        self.transport.layout().insertWidget(0, self.log_choice)
        self.transport.play_toggled.connect(self.toggle_play)
        self.transport.step_requested.connect(self.step)
        self.transport.seek_requested.connect(self.seek)
        self.transport.speed_changed.connect(self._on_speed)
        self.transport.loop_changed.connect(self._on_loop)
        self.transport.set_speed(session.settings.playback_speed)
        self.transport.loop_box.setChecked(session.settings.loop_playback)
        self.progress = QtWidgets.QProgressBar()
        self.progress.setMaximumWidth(220)
        self.progress.setTextVisible(True)
        self.progress.hide()
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.clicked.connect(self.cancel_loading)
        self.cancel_button.hide()
        self.bands = (
            PositionBands(plots.plots["pos"]) if "pos" in plots.plots else None
        )  # the INS's ±2σ
        plots.cursor_dragged.connect(self._on_cursor_dragged)
        session.seek_requested.connect(self.seek)
        session.open_requested.connect(self.open_files)

    @property
    def settings(self):
        return self.session.settings

    # --- opening ----------------------------------------------------------------------------
    def open_files(self, paths) -> None:
        """Load logs (drop, File → Open, recent, command line): the first is shown; all are listed."""
        session = self.session
        paths = [str(Path(p).expanduser()) for p in paths if str(p)]
        missing = [
            p for p in paths if not Path(p).exists()
        ]  # a folder here is an export: one recording
        for path in missing:
            session.banner.show_message(f"Cannot open {path}: no such file", "error")
            if self.settings.forget_recent_file(path):  # moved or deleted: not offered again
                session.recent_files_changed.emit()
        paths = [p for p in paths if p not in missing]
        if not paths:
            return
        for path in paths:
            if path not in session.listed_logs:
                session.listed_logs.append(path)
                self.log_choice.addItem(Path(path).name, path)
        self.log_choice.setCurrentIndex(self.log_choice.findData(paths[0]))
        if len(paths) > 1:
            # Each log is processed when it is chosen (processing all at once could take minutes).
            session.status.showMessage(
                f"{len(paths)} logs listed in the Replay bar; showing "
                f"{Path(paths[0]).name} — pick another there to process and show it.",
                10000,
            )
        self.load_log(paths[0])

    def load_log(self, path: str) -> None:
        session = self.session
        self.cancel_loading()
        used = session.column_maps.get(
            path
        )  # a CSV in no known format: the mapping it was given (imuscope.app.gui.file_drops)
        job = LoadLogJob(
            path,
            session.engine_spec(offline=True),
            self.settings.zupt,
            zupt_preset=session.zupt_spec(),
            column_map=used.record if used else None,
            fallback=session.log_fallback_spec(),
        )
        self._load_job = job
        self._show_progress(0.0, f"reading {Path(path).name}")
        session.jobs.start(job, self._on_log_loaded, partial(self._on_load_failed, path=path))

    def cancel_loading(self) -> None:
        if self._load_job is not None:
            self._load_job.cancel()
            self._load_job = None
        self._hide_progress()

    def on_job_progress(self, job, fraction: float, text: str) -> None:
        """Every job's progress: the loading (or processing) one's is shown."""
        if job is self._load_job:
            self._show_progress(fraction, text)

    def _on_load_failed(self, job, message: str, path: str) -> None:
        session = self.session
        if job is self._load_job:
            self._load_job = None
            self._hide_progress()
        index = self.log_choice.findData(path)
        if index >= 0 and (session.loaded is None or str(session.loaded.path) != path):
            self.log_choice.removeItem(index)
            session.listed_logs.remove(path)
        session.banner.show_message(f"Cannot replay {Path(path).name}: {message}", "error")
        self.load_failed.emit(message)

    def _on_reprocess_failed(self, job, message: str) -> None:
        if job is self._load_job:
            self._load_job = None
            self._hide_progress()
        self.session.banner.show_message(f"Processing failed: {message}", "error")

    def _show_progress(self, fraction: float, text: str) -> None:
        if fraction < 0:
            self.progress.setRange(0, 0)
        else:
            self.progress.setRange(0, 1000)
            self.progress.setValue(int(fraction * 1000))
        self.progress.setFormat(text)
        self.progress.setToolTip(text)
        self.progress.show()
        self.cancel_button.show()

    def _hide_progress(self) -> None:
        self.progress.hide()
        self.cancel_button.hide()

    def _on_log_loaded(self, job, loaded: LoadedLog) -> None:
        if job is not self._load_job:
            return  # superseded or cancelled
        session, clock = self.session, self.session.clock
        self._load_job = None
        self._hide_progress()
        self.about_to_show.emit(loaded)  # the live device goes
        session.loaded = loaded
        session.mode = "replay"
        session.log_opened.emit(
            loaded
        )  # its markers; a range of the previous log means nothing here
        session.replay_origin_enu = np.zeros(3)
        session.add_recent_file(loaded.path)
        if session.banner.kind == "info":
            session.banner.hide()
        self.show_zupt_advice()
        self.say_carried_settings(loaded)
        self.say_warnings(loaded)
        clock.load(loaded.results.time_s if len(loaded.results) else loaded.block.time_s)
        clock.speed = self.settings.playback_speed
        clock.loop = self.settings.loop_playback
        self.transport.set_range(clock.start_s, clock.stop_s)
        self.compare.open_log(loaded)
        self.show_full_log()
        self.plots.show_cursor(True)
        self.plots.set_x_window(
            clock.start_s, min(clock.stop_s, clock.start_s + self.settings.plot_window_s)
        )
        self.show_position(force=True)
        self.log_loaded.emit(loaded)

    def leave(self) -> None:
        """No log on screen any more (a device is connected)."""
        session = self.session
        if session.mode != "replay":
            return
        session.clock.playing = False
        session.loaded = None
        session.mode = "idle"
        self.replay_sd = None
        self.scene.uncertainty.hide()
        if self.bands is not None:
            self.bands.hide()
        self.compare.forget()
        self.left.emit()

    def show_zupt_advice(self) -> None:
        """Offer the foot preset when the loaded log is a walk whose stances the detector misses."""
        loaded, banner = self.session.loaded, self.session.banner
        # the automatic detector chooses for a walk itself: the advice is for the hand-held one
        wanted = loaded is not None and loaded.zupt and spec_name(loaded.zupt_preset) == "hand"
        advice = loaded.zupt_advice if wanted else None
        if advice:
            offer_foot_preset(
                banner, f"{loaded.path.name}: {advice}", lambda: self.preset_wanted.emit("foot")
            )
        else:
            banner.retract("zupt-advice")

    def say_carried_settings(self, loaded: LoadedLog) -> None:
        """A log is processed with the engine and detector chosen before (for another log, or in
        an earlier session): the banner says which, with a button back to the defaults, so no
        choice made for one log carries over to the next unsaid."""
        banner = self.session.banner
        if banner.isVisible() and banner.topic == "zupt-advice":
            return  # the advice names the detector and offers the one that suits this log
        carried = carried_settings(loaded)
        if not carried:
            banner.retract("carried-settings")
            say_mounting(
                banner, loaded.path.name, loaded.mounting
            )  # what the automatic detector chose
            return
        banner.show_message(
            f"{loaded.path.name} is processed with what was chosen before: {', '.join(carried)}.",
            "info",
            topic="carried-settings",
            action=("Use the defaults", self._use_defaults),
        )

    def say_warnings(self, loaded: LoadedLog) -> None:
        """What reading the log found (units that look wrong, gravity removed: imuscope.core.logs.checks)
        and a trajectory no motion makes, in the banner as a warning, before any advice; for a
        CSV read with a column map, which mapping, with a button to change it."""
        from imuscope.app.gui.read_notes import read_notes

        banner = self.session.banner
        used = (
            self.session.column_maps.get(str(loaded.path))
            if loaded.column_map is not None
            else None
        )
        text, kind = read_notes(loaded.path, loaded.warnings(), used.how if used else None)
        if text is None:
            banner.retract("read-warnings")
            return
        action = None
        if used is not None:
            action = (
                "Change the mapping…",
                lambda: self.session.mapping_change_requested.emit(str(loaded.path)),
            )
        banner.show_message(text, kind, topic="read-warnings", action=action)

    def _use_defaults(self) -> None:
        self.preset_wanted.emit("auto")
        self.engine_wanted.emit("default")
        if not self.settings.zupt:
            self.zupt_wanted.emit(True)

    # --- showing ----------------------------------------------------------------------------
    def show_full_log(self) -> None:
        """The whole log's columns into the plots, from the position origin chosen."""
        session = self.session
        loaded, origin = session.loaded, session.replay_origin_enu
        columns = display_columns(
            loaded.block, loaded.results, zupt_params(loaded.profile, loaded.zupt_preset)
        )
        pos = np.asarray(loaded.results.pos_m, dtype=float) - origin
        for i, axis in enumerate("xyz"):
            columns[f"pos_m_{axis}"] = pos[:, i]
            columns[f"true_pos_m_{axis}"] = columns[f"true_pos_m_{axis}"] - origin[i]
        session.replay_columns, session.replay_pos = columns, pos
        self.replay_sd = position_sd(loaded.results)  # (n, 3) σ ENU (m), or None: nothing drawn
        if self.bands is not None:
            self.bands.show(loaded.block.time_s, pos, self.replay_sd)
        self.plots.set_truth_available(loaded.block.has_truth)
        self.plots.set_data(loaded.block.time_s, columns.__getitem__)
        self.compare.refresh()
        self._last_shown_position = None
        session.results_shown.emit()  # a reprocessed log: the same range, the new results

    def show_position(self, force: bool = False) -> None:
        """The cursor's sample in the 3D view, the plots' cursor and readouts, the transport."""
        session = self.session
        loaded, clock = session.loaded, session.clock
        if loaded is None:
            return
        position = clock.position_s
        if not force and self._last_shown_position == position:
            return
        self._last_shown_position = position
        index = clock.index()
        session.replay_moved.emit(index, force)
        results, block, shown_pos = loaded.results, loaded.block, session.replay_pos
        self.scene.set_pose(results.quat[index], shown_pos[index])
        self.scene.uncertainty.show(
            shown_pos[index], None if self.replay_sd is None else self.replay_sd[index]
        )
        self.compare.show_pose(index)  # another engine's or the reference's, on the same samples
        acc = block.acc_g[index] if block.acc_valid[index] else None
        valid_mag = np.flatnonzero(block.mag_valid[: index + 1])
        mag = block.mag_gauss[valid_mag[-1]] if len(valid_mag) else None
        self.scene.set_vectors(acc, mag, results.vel_mps[index])
        if self.settings.replay_tail:  # the live view's fading tail, by choice
            self.scene.set_trail(results.time_s, shown_pos, self.settings.trail_s, position)
        else:  # what the log holds: the whole path, the board where the cursor is
            self.scene.set_path(results.time_s, shown_pos, position)
        self.plots.set_cursor(position)
        columns = session.replay_columns
        if clock.playing or force:
            self.plots.keep_cursor_visible()
            now = time.monotonic()
            if force or now - self._last_y_fit >= Y_FIT_INTERVAL_S:
                self._last_y_fit = now
                start, stop = self.plots.x_window()
                self.plots.fit_y_ranges(block.time_s, columns.__getitem__, start, stop)
        # paused or seeking: at once; playing: a few times a second
        self.plots.show_values(
            lambda name: float(columns[name][index]),
            every_s=READOUT_INTERVAL_S if clock.playing and not force else 0.0,
        )
        self.transport.show_position(position, clock.playing)

    def frame(self) -> None:
        """Each display frame: a playing cursor moves on by the wall time since the last."""
        now = time.monotonic()
        wall_dt, self._last_frame_wall = now - self._last_frame_wall, now
        if self.session.mode == "replay" and self.session.clock.playing:
            self.session.clock.advance(wall_dt)
            self.show_position()

    def reset_position(self) -> None:
        """The cursor's position becomes the origin of the positions shown."""
        session = self.session
        session.replay_origin_enu = np.asarray(
            session.loaded.results.pos_m[session.clock.index()], dtype=float
        )
        self.show_full_log()
        self.show_position(force=True)

    # --- the transport ----------------------------------------------------------------------
    def toggle_play(self) -> None:
        """Space on a replay: play / pause (at the end: again from the start)."""
        clock = self.session.clock
        if self.session.mode != "replay":
            return
        if not clock.playing and clock.position_s >= clock.stop_s:
            clock.seek(clock.start_s)  # play again from the start
        clock.playing = not clock.playing
        self._last_frame_wall = time.monotonic()
        self.show_position(force=True)

    def step(self, samples: int) -> None:
        if self.session.mode != "replay":
            return
        self.session.clock.step(samples)
        self.show_position(force=True)

    def seek(self, time_s: float) -> None:
        if self.session.mode != "replay":
            return
        self.session.clock.seek(time_s)
        self.show_position(force=True)

    def _on_cursor_dragged(self, time_s: float) -> None:
        if self.session.mode != "replay":
            return
        self.session.clock.seek(time_s)
        self.show_position()

    def _on_speed(self, speed: float) -> None:
        self.session.clock.speed = speed
        self.settings.playback_speed = speed

    def _on_loop(self, loop: bool) -> None:
        self.session.clock.loop = loop
        self.settings.loop_playback = loop

    # --- processing again -------------------------------------------------------------------
    def reprocess(self) -> None:
        """Engine or ZUPT changed on a loaded log: rerun the pipeline in the background."""
        session = self.session
        if session.loaded is None:
            return
        if self._load_job is not None:
            self._load_job.cancel()
        engine = session.engine_spec(offline=True)
        job = ProcessJob(
            session.loaded.block,
            engine,
            self.settings.zupt,
            session.loaded.profile,
            session.zupt_spec(),
            fallback=session.log_fallback_spec(),
        )
        self._load_job = job
        self._show_progress(-1.0, f"processing with {engine}")
        session.jobs.start(
            job, partial(self._on_reprocessed, loaded=session.loaded), self._on_reprocess_failed
        )

    def engine_params_changed(self, main_changed: bool) -> None:
        """Engine parameters were set: process the log again if its engine's changed, and the
        engines compared (their results are kept by name) when shown."""
        if main_changed:
            self.reprocess()  # another log compared is processed again when this one is done
        self.compare.engine_params_changed()

    def _on_reprocessed(self, job, results, loaded: LoadedLog) -> None:
        session = self.session
        if job is not self._load_job or loaded is not session.loaded:
            return
        self._load_job = None
        self._hide_progress()
        detector_changed = (job.zupt, job.zupt_preset) != (loaded.zupt, loaded.zupt_preset)
        engine_changed = job.engine != loaded.engine
        loaded.results, loaded.engine, loaded.zupt, loaded.zupt_preset = (
            results,
            job.engine,
            job.zupt,
            job.zupt_preset,
        )
        loaded.mounting = job.mounting
        self.compare.results_replaced(detector_changed, engine_changed)
        if detector_changed:
            self.show_zupt_advice()
        self.say_warnings(loaded)  # the trajectory's own warnings change with the processing
        if not (self.session.banner.isVisible() and self.session.banner.topic == "zupt-advice"):
            say_mounting(self.session.banner, loaded.path.name, loaded.mounting)
        self.show_full_log()
        self.show_position(force=True)
        self.reprocessed.emit()
