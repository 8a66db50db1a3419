"""Engine parameters, detector thresholds and setup files: Device → Engine parameters…, ZUPT →
Detector thresholds…, File → Export / Import setup… (a part of the window).

The engine box holds a name ("default", "vqf", …) and the ZUPT menu a preset ("hand", "foot");
the values the user set live beside them in ``settings.engine_params`` (engine name →
{parameter: value}) and ``settings.zupt_params`` (preset → {threshold: value}).
``Session.engine_spec`` and ``Session.zupt_spec`` join each pair into the spec every job, the live
pipeline and the scores are given ("vqf:tauMag=15", "foot:gyro_threshold_dps=40"), so a setting
holds wherever it applies: live, on a loaded log, for the compared engine or log, in the scores
and in a saved report. A change goes out as ``processing_changed`` (a :class:`ProcessingChange`):
the live view and the replay each do their part of it.
"""

from __future__ import annotations

from dataclasses import dataclass

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.core.session import backend
from imuscope.app.gui.actions import make_action
from imuscope.app.gui.exports import ask_save_path


@dataclass(frozen=True)
class ProcessingChange:
    """What a change of the processing settings asks of the live view and the replay."""

    live_changed: bool  # the live engine's spec (or the detector's) changed: a new live pipeline
    live_mark: str  # the label of the dashed line in the live plots where it changed
    compared_changed: bool = False  # only the live compared engine's spec changed
    replay_main_changed: bool = False  # the loaded log's engine (or detector) must run again
    replay_compared_changed: bool = False  # the compared engines' cached results are stale
    widgets_from_settings: bool = (
        False  # a setup changed the engine box and the ZUPT menu's choices
    )


class TuningPart(QtCore.QObject):
    """Parameters per engine and thresholds per detector preset, and the setup file."""

    processing_changed = QtCore.Signal(object)  # ProcessingChange

    def __init__(self, session, parent_widget, plot_choice, xy):
        """``plot_choice``, ``xy``: the parts a setup file's plots go to."""
        super().__init__(parent_widget)
        self.session, self.plot_choice, self.xy = session, plot_choice, xy
        self.engine_params_action = make_action(
            parent_widget,
            "Engine parameters…",
            lambda: self.edit_engine_parameters(),
            "Ctrl+E",
            tip="Set the orientation engines' parameters (VQF's time constants, Fusion's gain, …); live and the "
            "loaded log are processed with them",
        )
        self.detector_action = make_action(
            parent_widget,
            "Detector thresholds…",
            lambda: self.edit_detector_thresholds(),
            tip="Set the stationary detector's thresholds for each preset (quiet time, |a| − 1 g, |ω|); the "
            "detector plot shows them as its dashed 1",
        )
        self.export_setup_action = make_action(
            parent_widget,
            "Export setup…",
            lambda: self.export_setup(),
            tip="The engine and its parameters, the detector's thresholds and the plots, as a file to share",
        )
        self.import_setup_action = make_action(
            parent_widget,
            "Import setup…",
            lambda: self.import_setup(),
            tip="Put a setup file in force (dropping it on the window does the same)",
        )
        self.live_compare_spec = lambda: ""  # the live compared engine's spec: given by the window

    @property
    def settings(self):
        return self.session.settings

    def edit_engine_parameters(self):
        """Open Device → Engine parameters… on the engine in use; OK puts the values in force."""
        from imuscope.app.gui.parameters_dialog import ParametersDialog
        from imuscope.core.fusion import ENGINES

        current = backend.engine_to_tune(
            self.settings.engine, offline=self.session.mode == "replay"
        )
        dialog = ParametersDialog(
            "Engine parameters",
            "Engine",
            {name: cls.parameters for name, cls in ENGINES.items()},
            self.settings.engine_params,
            current,
            {name: cls.description for name, cls in ENGINES.items()},
            self.session.dialog_parent,
        )
        dialog.applied.connect(self.set_engine_params)
        self.engine_params_dialog = dialog
        dialog.open()
        return dialog

    def set_engine_params(self, params_by_engine: dict) -> None:
        """Put ``params_by_engine`` (engine name → {parameter: value}) in force: the live
        pipeline starts again and the loaded log is processed again when their engine's
        parameters changed; compared engines are computed again when shown."""
        session = self.session
        live_before = session.engine_spec(offline=False)
        replay_before = (
            session.engine_spec(offline=True),
            session.log_fallback_spec(),
        )  # the auto default's fallback too
        compared_before = self.live_compare_spec()
        self.settings.engine_params = {
            name: dict(values) for name, values in params_by_engine.items() if values
        }
        session.settings_saved.emit()
        live_changed = session.engine_spec(offline=False) != live_before
        self.processing_changed.emit(
            ProcessingChange(
                live_changed=live_changed,
                live_mark=session.engine_spec(offline=False),
                compared_changed=not live_changed and self.live_compare_spec() != compared_before,
                replay_main_changed=(session.engine_spec(offline=True), session.log_fallback_spec())
                != replay_before,
                replay_compared_changed=True,
            )
        )
        changed = (
            ", ".join(
                backend.engine_spec_for(name, self.settings.engine_params, True)
                for name in self.settings.engine_params
            )
            or "every engine on its defaults"
        )
        session.status.showMessage(f"Engine parameters: {changed}", 5000)

    def edit_detector_thresholds(self):
        """Open ZUPT → Detector thresholds… on the preset in use; OK puts the values in force."""
        from imuscope.app.gui.parameters_dialog import ParametersDialog
        from imuscope.core.motion.zupt import ZUPT_PRESETS, detector_parameters

        about = {
            "hand": "Hand-held or carried: still means no turn above a few degrees a second.",
            "foot": "Foot-mounted: a stance still shows up to tens of degrees a second and a tenth of a g.",
        }
        dialog = ParametersDialog(
            "Detector thresholds",
            "Preset",
            {name: detector_parameters(name) for name in ZUPT_PRESETS},
            self.settings.zupt_params,
            self.settings.zupt_preset if self.settings.zupt_preset in ZUPT_PRESETS else "hand",
            about,
            self.session.dialog_parent,
        )
        dialog.applied.connect(self.set_zupt_params)
        self.detector_dialog = dialog
        dialog.open()
        return dialog

    def set_zupt_params(self, params_by_preset: dict) -> None:
        """Put ``params_by_preset`` (preset → {threshold: value}) in force: live and the loaded
        log are processed again when the detector in use changed (its plot's ratios too)."""
        session = self.session
        before = session.zupt_spec()
        self.settings.zupt_params = {
            name: dict(values) for name, values in params_by_preset.items() if values
        }
        session.settings_saved.emit()
        changed = session.zupt_spec() != before
        self.processing_changed.emit(
            ProcessingChange(
                live_changed=changed,
                live_mark=f"ZUPT {session.zupt_spec()}",
                replay_main_changed=changed,
            )
        )
        session.status.showMessage(f"Stationary detector: {session.zupt_spec()}", 5000)

    # --- the whole setup (imuscope.app.setup_file) ------------------------------------------------------
    def export_setup(self, path: str | None = None):
        """File → Export setup…: engine, parameters, detector and plots as one JSON file."""
        from imuscope.app.setup_file import write_setup

        path = path or ask_save_path(
            self.session.dialog_parent,
            "Export setup",
            "imuscope-setup.json",
            "imuscope setup (*.json)",
        )
        if not path:
            return None
        try:
            written = write_setup(self.settings, path)
        except OSError as exc:
            self.session.banner.show_message(f"Cannot write {path}: {exc.strerror or exc}", "error")
            return None
        self.session.status.showMessage(f"Saved the setup to {written}", 5000)
        return written

    def import_setup(self, path: str | None = None) -> bool:
        """File → Import setup… (or a setup dropped on the window): put its engine, parameters,
        detector and plots in force; a bad file changes nothing and says why."""
        from imuscope.app.setup_file import read_setup
        from imuscope.core.errors import LogFormatError

        if path is None:
            path, _ = QtWidgets.QFileDialog.getOpenFileName(
                self.session.dialog_parent, "Import setup", "", "imuscope setup (*.json)"
            )
            if not path:
                return False
        try:
            setup = read_setup(path)
        except LogFormatError as exc:
            self.session.banner.show_message(f"Not imported: {exc}", "error")
            return False
        self._apply_setup(setup)
        self.session.status.showMessage(f"Setup of {path} in force", 5000)
        return True

    def _apply_setup(self, setup: dict) -> None:
        from imuscope.core.motion.zupt import ZUPT_PRESETS

        self.plot_choice.apply_setup(setup)
        if "xy_plots" in setup:  # the file's XY plots in place of the open ones
            self.xy.close_xy_plots()
            self.xy.open_remembered_xy_plots(setup["xy_plots"])
        # the processing choices all at once, then one restart or one reprocess, not one per choice
        settings = self.settings
        for key in ("engine_params", "zupt_params"):
            if key in setup:
                setattr(
                    settings,
                    key,
                    {name: dict(values) for name, values in setup[key].items() if values},
                )
        if setup.get("zupt_preset") in ZUPT_PRESETS or setup.get("zupt_preset") == "auto":
            settings.zupt_preset = setup["zupt_preset"]
            if settings.zupt_preset in ("foot", "auto"):
                self.session.banner.retract("zupt-advice")  # as choosing it in the menu does
        if "zupt" in setup:
            settings.zupt = bool(setup["zupt"])
        if "engine" in setup and setup["engine"] in backend.engine_names():
            settings.engine = setup["engine"]
        live = backend.engine_in_use(self.session.engine_spec(offline=False), offline=False)
        self.processing_changed.emit(
            ProcessingChange(
                live_changed=True,
                live_mark=f"setup: {live}",
                replay_main_changed=True,
                replay_compared_changed=True,
                widgets_from_settings=True,
            )
        )
        self.session.settings_saved.emit()
