"""Replay → Score the engines…: every engine on the loaded log, or on the selected range as a log
of its own, in the background; a dialog shows the figures and puts the chosen engine on screen.

A part of the window (``imuscope.app.gui.session``); the scoring is ``imuscope.core.analysis.scoring``'s, as ``imuscope
score`` runs it, offline as the window processes a loaded log. A row chosen in a score table is
put in force through the tuning part (its parameters) and ``engine_wanted`` / ``preset_wanted``
(the engine box and the ZUPT menu, the window's).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from pyqtgraph.Qt import QtCore

from imuscope.core.session import backend
from imuscope.app.gui.actions import make_action
from imuscope.app.gui.workers import AnalysisJob


class ScoresPart(QtCore.QObject):
    """Score every engine on what is loaded; use the one chosen."""

    scores_shown = QtCore.Signal(
        object
    )  # the ScoreDialog of Replay → Score the engines…, once computed
    engine_wanted = QtCore.Signal(str)  # put this engine name in the engine box and process with it
    preset_wanted = QtCore.Signal(str)  # use this stationary-detector preset

    def __init__(self, session, parent_widget, tuning, range_samples):
        """``tuning``: the TuningPart; ``range_samples()``: the selected range's rows (a slice) or None."""
        super().__init__(parent_widget)
        self.session, self.tuning, self._range_samples = session, tuning, range_samples
        self.score_action = make_action(
            parent_widget,
            "Score the engines…",
            self.score_engines,
            tip="Every engine on the loaded log (or the selected range): attitude error against its reference, "
            "position error, where the trajectory ended, speed",
        )
        self.score_logs_action = make_action(
            parent_widget,
            "Score the engines on every listed log…",
            lambda: self.score_every_log(),
            tip="Every engine on each log of the Replay bar's list: each engine's mean, and each log's own table",
        )
        self.tune_action = make_action(
            parent_widget,
            "Tune an engine…",
            lambda: self.tune_engine(),
            "Ctrl+Shift+T",
            tip="Score the loaded log (or the selected range) with several values of one engine parameter; "
            "the row chosen puts that value in force",
        )
        self.actions = (self.score_action, self.score_logs_action, self.tune_action)
        for action in self.actions:  # they need a loaded log
            action.setEnabled(False)
        session.mode_changed.connect(
            lambda mode: [action.setEnabled(mode == "replay") for action in self.actions]
        )

    @property
    def settings(self):
        return self.session.settings

    def score_engines(self) -> None:
        """Score every engine on the loaded log, or on the selected range; ``scores_shown`` says when."""
        self._score_specs(self.session.every_engine_spec(), "every engine")

    def score_every_log(
        self, specs: list[str] | None = None, detectors=(None,), swept=None
    ) -> None:
        """Replay → Score the engines on every listed log…: each engine (``specs``; default every
        one, with its parameters) on each log of the Replay bar's list, in the background; the
        table shows each engine's mean, and each log's own table is a choice above it. A tuning
        (``swept``) charts the mean error against the value. ``scores_shown`` says when."""
        from imuscope.app.gui.workers import ScoreLogsJob

        paths = list(self.session.listed_logs)
        if not paths:
            self.session.banner.show_message(
                "Drop logs or a folder on the window to score the engines on them.", "warning"
            )
            return
        job = ScoreLogsJob(
            paths,
            specs or self.session.every_engine_spec(),
            self.settings.zupt,
            self.session.zupt_spec(),
            detectors=tuple(detectors),
        )
        self.session.jobs.start(
            job,
            partial(self._on_log_scores_done, swept=swept),
            "Cannot score the listed logs",
            announced=True,
        )
        self.session.status.showMessage(f"Scoring every engine on {len(paths)} logs…")

    def _on_log_scores_done(self, job, result, swept=None) -> None:
        from imuscope.app.gui.score_dialog import ScoreDialog
        from imuscope.core.analysis.scoring import mean_engine_scores

        per_log, problems = result
        self.session.status.clearMessage()
        if not per_log:
            self.session.banner.show_message(
                "No listed log could be scored: " + "; ".join(problems), "error"
            )
            return
        means = mean_engine_scores([scores for _, scores in per_log])
        note = (
            f"Each engine offline on each of the {len(per_log)} logs, with its calibration, the ZUPT settings and "
            "the engine parameters in use. The mean of each error is over the logs that have its reference; "
            "where each trajectory ended and the speed over every log. Bold: the best of a column. Pick a log "
            "above the table for its own figures; double-click an engine to use it."
        )
        if problems:
            note += "\nNot scored: " + "; ".join(problems)
        title = f"the mean of {len(per_log)} logs"
        self.score_dialog = ScoreDialog(
            means,
            title,
            note,
            self.session.dialog_parent,
            swept=swept,
            pages=[(Path(path).name, scores) for path, scores in per_log],
        )
        self.score_dialog.score_chosen.connect(self.use_score)
        self.score_dialog.show()
        self.scores_shown.emit(self.score_dialog)

    def tune_engine(self):
        """Replay → Tune an engine…: ask for an engine (or the stationary detector), a parameter
        and values; score each value on the loaded log (or the range) as Score the engines…
        does, the engine in use with the detector's values."""
        from imuscope.app.gui.tune_dialog import DETECTOR_PREFIX, TuneDialog
        from imuscope.core.fusion import ENGINES
        from imuscope.core.motion.zupt import ZUPT_PRESETS, detector_parameters, parse_detector_spec

        if self.session.loaded is None:
            return None
        parameters = {name: cls.parameters for name, cls in ENGINES.items()}
        values = {
            name: backend.usable_engine_values(name, self.settings.engine_params)
            for name in ENGINES
        }
        for preset in ZUPT_PRESETS:  # the detector's thresholds, tuned under the engine in use
            parameters[DETECTOR_PREFIX + preset] = detector_parameters(preset)
            values[DETECTOR_PREFIX + preset] = parse_detector_spec(
                backend.detector_spec_for(preset, self.settings.zupt_params)
            )[1]
        dialog = TuneDialog(
            parameters,
            values,
            backend.engine_to_tune(self.settings.engine, offline=True),
            self.session.dialog_parent,
            listed_logs=len(self.session.listed_logs),
        )
        dialog.accepted.connect(lambda: self._tune(dialog))
        self.tune_dialog = dialog
        dialog.open()
        return dialog

    def _tune(self, dialog) -> None:
        """The tuning the dialog asks for: on the loaded log (or the range), or on every listed log."""
        # a detector tuned: under the engine the window runs with that detector (imuscope.core.motion.auto_choice)
        detector = next((d for d in dialog.detectors if d), None)
        specs = dialog.specs or [self.session.engine_spec(offline=True, detector=detector)]
        swept = (dialog.parameter_box.currentData(), dialog.swept_values())
        if dialog.on_every_log:
            self.score_every_log(specs, dialog.detectors, swept=swept)
        else:
            self._score_specs(
                specs, f"{swept[0]} of {dialog.engine}", dialog.detectors, swept=swept
            )

    def _score_specs(self, specs: list[str], what: str, detectors=(None,), swept=None) -> None:
        """Score ``specs`` (each once per detector of ``detectors``, None: the one in use) on the
        loaded log or the selected range in the background."""
        from imuscope.core.analysis.scoring import score_engines

        if self.session.loaded is None:
            return
        loaded = self.session.loaded
        index = self._range_samples()
        block = loaded.block if index is None else loaded.block.take(index)
        if len(block) < 2:
            self.session.banner.show_message(
                "The range holds no samples to score the engines on.", "warning"
            )
            return
        start_s, stop_s = (float(block.time_s[0]), float(block.time_s[-1]))
        where = "the whole log" if index is None else f"{start_s:.1f}–{stop_s:.1f} s"
        score = partial(
            score_engines,
            names=specs,
            profile=backend.zupt_profile(loaded.profile, loaded.zupt_preset),
            offline=True,
            zupt=loaded.zupt,
            detectors=tuple(detectors),
        )
        self.session.jobs.start(
            AnalysisJob("score", block, score, f"scores of {what}"),
            partial(self._on_scores_done, title=f"{loaded.path.name}, {where}", swept=swept),
            "Cannot score the engines",
            announced=True,
        )
        self.session.status.showMessage(f"Scoring {what} on {where}…")

    def _on_scores_done(self, job, scores, title: str, swept=None) -> None:
        from imuscope.app.gui.score_dialog import ScoreDialog
        from imuscope.core.analysis.truth import has_reference_attitude

        self.session.status.clearMessage()
        reference = (
            "against the log's reference"
            if has_reference_attitude(job.block)
            else "the log has no reference: where each trajectory ended against its start (for a walk "
            "back to its start, the loop-closure error)"
        )
        note = (
            f"Each engine offline, as the window processes a loaded log, with its calibration, the ZUPT "
            f"settings and the engine parameters in use; {reference}. Bold: the best of a column. Double-click an engine to use it."
        )
        self.score_dialog = ScoreDialog(
            scores, title, note, self.session.dialog_parent, swept=swept
        )
        self.score_dialog.score_chosen.connect(self.use_score)
        self.score_dialog.show()
        self.scores_shown.emit(self.score_dialog)

    def use_score(self, score) -> None:
        """A row of a score table put in force: its detector's thresholds (a detector tuning),
        then its engine with its parameters."""
        if score.detector:
            from imuscope.core.motion.zupt import parse_detector_spec

            preset, values = parse_detector_spec(score.detector)
            self.tuning.set_zupt_params({**self.settings.zupt_params, preset: values})
            self.preset_wanted.emit(preset)
            if score.engine == backend.resolved_engine_spec(
                self.settings.engine, self.settings.engine_params, True
            ):
                return  # the engine in use ("default" too): processed with the new detector already
        self.use_engine(score.engine, exact=True)

    def use_engine(self, name: str, exact: bool = False) -> None:
        """Put ``name`` in the engine box and process with it (as choosing it there does). A spec
        ("smooth:tauMag=20") sets that engine's parameters to its values first; with ``exact``
        (a row of a score table) a bare name too, to the engine's defaults; otherwise a bare name
        keeps the parameters set for it."""
        from imuscope.core.fusion import parse_engine_spec
        from imuscope.core.params import split_spec

        values = None
        if name != "default" and (exact or split_spec(name)[1]):
            name, values = parse_engine_spec(name, offline=True)
        else:
            name = split_spec(name)[0]
        if values is not None and values != backend.usable_engine_values(
            name, self.settings.engine_params
        ):
            self.tuning.set_engine_params({**self.settings.engine_params, name: values})
        self.engine_wanted.emit(name)
