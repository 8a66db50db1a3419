"""The compare box on a replay: a second trajectory beside the first (another engine's, the
engine on its defaults, the log's reference, another listed log's), and its attitude dashed in
the attitude plot and outlined around the board in the 3D view.

A part of the window (``imuscope.app.gui.session``). What it needs computing is computed in the
background (``imuscope.app.gui.jobs``) and kept per log (``LoadedLog.compare_results``), so choosing it
again is at once. Live, the same box drives :class:`imuscope.app.gui.live_compare.LiveComparePart`.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
from pyqtgraph.Qt import QtCore

from imuscope.core.params import spec_name
from imuscope.core.session import backend
from imuscope.app.gui.compare_choices import DEFAULTS_TRAIL, LOG_TRAIL, REFERENCE_TRAIL
from imuscope.core.session.display_frame import COMPARE_ATTITUDE_COLUMNS, compare_attitude_columns
from imuscope.app.gui.icons import line_icon
from imuscope.app.gui.scene3d import COMPARE_TRAIL_COLOUR
from imuscope.app.gui.workers import LoadedLog, LoadLogJob, ProcessJob
from imuscope.core.analysis.truth import has_reference_position


class ReplayComparePart(QtCore.QObject):
    """The second trajectory of a replay; ``compare_quat``: its attitude per sample (or None)."""

    def __init__(self, session, scene, plots, compare_choice):
        super().__init__(compare_choice)
        self.session, self.scene, self.plots, self.compare_choice = (
            session,
            scene,
            plots,
            compare_choice,
        )
        self.compare_quat: np.ndarray | None = (
            None  # the compared attitude per sample of the log (engine, reference)
        )

    def add_compare_item(self, text: str, data: str, index: int | None = None) -> None:
        """An entry of the compare box, with the second trajectory's colour as its legend."""
        icon = line_icon(COMPARE_TRAIL_COLOUR)
        if index is None:
            self.compare_choice.addItem(icon, text, data)
        else:
            self.compare_choice.insertItem(index, icon, text, data)

    def forget(self) -> None:
        """Nothing compared (a new log, or none)."""
        self.scene.set_compare_trail(None)
        self.compare_quat = None
        self.scene.set_compare_pose(None)

    def open_log(self, loaded: LoadedLog) -> None:
        """A new log on screen: nothing compared yet; its reference and the other listed logs offered."""
        self.forget()
        self.compare_choice.setCurrentIndex(0)
        self._offer_log_trails()
        self._offer_reference_trail(has_reference_position(loaded.block))

    def _offer_reference_trail(self, available: bool) -> None:
        """List "compare: reference" while the loaded log has a reference position."""
        index = self.compare_choice.findData(REFERENCE_TRAIL)
        if available and index < 0:
            self.add_compare_item("compare: reference (truth)", REFERENCE_TRAIL, index=1)
        elif not available and index >= 0:
            self.compare_choice.removeItem(index)

    def _offer_log_trails(self) -> None:
        """List "compare: log NAME" for every other log in the Replay bar: a second trial of the
        same path, a run before and after a calibration."""
        for index in reversed(range(self.compare_choice.count())):
            if str(self.compare_choice.itemData(index)).startswith(LOG_TRAIL):
                self.compare_choice.removeItem(index)
        loaded = self.session.loaded
        shown = str(loaded.path) if loaded is not None else None
        for path in self.session.listed_logs:
            if path != shown:
                self.add_compare_item(f"compare: log {Path(path).name}", LOG_TRAIL + path)

    def refresh(self) -> bool:
        """Show the chosen second trajectory if it is at hand (the reference, or an engine's
        results computed before), from the current origin, and its attitude dashed in the
        attitude plot (on the same samples only: another log's is not); False when it must be
        computed."""
        choice, loaded = self.compare_choice.currentData(), self.session.loaded
        if not choice or loaded is None:
            self.scene.set_compare_trail(None)
            self._show_compare_attitude(None)
            return True
        columns = self.session.replay_columns
        if choice == REFERENCE_TRAIL:
            self.scene.set_compare_trail(
                np.column_stack([columns[f"true_pos_m_{a}"] for a in "xyz"])
            )
            self._show_compare_attitude(loaded.block.true_quat)
            return True
        cached = loaded.compare_results.get(choice)
        origin = self.session.replay_origin_enu
        self.scene.set_compare_trail(None if cached is None else np.asarray(cached.pos_m) - origin)
        self._show_compare_attitude(
            None if cached is None or str(choice).startswith(LOG_TRAIL) else cached.quat
        )
        return cached is not None

    def show_pose(self, index: int) -> None:
        """The compared attitude at row ``index`` of the log (the outline around the board)."""
        self.scene.set_compare_pose(None if self.compare_quat is None else self.compare_quat[index])

    def _show_compare_attitude(self, quat) -> None:
        """The attitude plot's dashed second attitude, and the 3D view's outline of the board:
        ``quat`` (one per sample of the log) or none."""
        session, loaded = self.session, self.session.loaded
        self.compare_quat = None if quat is None else np.asarray(quat, dtype=float)
        if loaded is not None and session.clock.index() < len(loaded.block):
            self.show_pose(session.clock.index())
        columns = session.replay_columns
        if quat is None and np.isnan(columns[COMPARE_ATTITUDE_COLUMNS[0]]).all():
            return  # nothing shown, nothing to show: no redraw
        columns.update(compare_attitude_columns(len(loaded.block), quat))
        self.plots.set_data(loaded.block.time_s, columns.__getitem__)

    def choose(self, choice: str) -> None:
        """The compare box's ``choice`` on a replay: shown at once if at hand, else computed."""
        session, loaded, settings = self.session, self.session.loaded, self.session.settings
        if self.refresh():
            return
        done = partial(self._on_compare_done, loaded=loaded, choice=choice)
        if (
            choice == DEFAULTS_TRAIL
        ):  # the engine on screen without the parameters set: what the tuning changed
            session.jobs.start(
                ProcessJob(
                    loaded.block,
                    backend.engine_to_tune(
                        spec_name(session.engine_spec(offline=True)), offline=True
                    ),
                    settings.zupt,
                    loaded.profile,
                    session.zupt_spec(),
                ),
                done,
                "Processing failed",
            )
            return
        if choice.startswith(LOG_TRAIL):  # the other log, read and processed as this one is
            path = choice[len(LOG_TRAIL) :]
            used = session.column_maps.get(path)  # a CSV in no known format: read as it was mapped
            session.jobs.start(
                LoadLogJob(
                    path,
                    session.engine_spec(offline=True),
                    settings.zupt,
                    zupt_preset=session.zupt_spec(),
                    column_map=used.record if used else None,
                ),
                partial(self._on_compare_log_done, loaded=loaded, choice=choice),
                "Cannot compare with that log",
            )
            session.status.showMessage(f"Processing {Path(path).name} to compare…", 5000)
            return
        session.jobs.start(
            ProcessJob(
                loaded.block,
                session.engine_spec(choice, offline=True),
                settings.zupt,
                loaded.profile,
                session.zupt_spec(),
            ),
            done,
            "Processing failed",
        )

    def _on_compare_log_done(self, job, other: LoadedLog, loaded: LoadedLog, choice: str) -> None:
        self.session.status.clearMessage()  # "Processing … to compare…" is done
        self._on_compare_done(job, other.results, loaded, choice)

    def _on_compare_done(self, job, results, loaded: LoadedLog, choice: str) -> None:
        loaded.compare_results[choice] = results
        if loaded is self.session.loaded and self.compare_choice.currentData() == choice:
            self.refresh()

    def engine_params_changed(self) -> None:
        """Engine parameters were set: the engines compared are computed again (their results
        are kept by name) when shown; another log compared waits for this one's processing."""
        loaded = self.session.loaded
        for key in [key for key in loaded.compare_results if not str(key).startswith(LOG_TRAIL)]:
            del loaded.compare_results[key]
        if not str(self.compare_choice.currentData()).startswith(LOG_TRAIL):
            self.choose(self.compare_choice.currentData())

    def results_replaced(self, detector_changed: bool, engine_changed: bool) -> None:
        """The loaded log was processed again: what was compared with the old processing goes."""
        loaded = self.session.loaded
        if not (detector_changed or engine_changed):
            return
        stale = [
            key
            for key in loaded.compare_results  # another log is processed as this one is
            if detector_changed or str(key).startswith(LOG_TRAIL) or key == DEFAULTS_TRAIL
        ]
        for key in stale:
            del loaded.compare_results[key]
        if stale:
            self.choose(self.compare_choice.currentData())  # recompute the one shown
