"""Replay → Score the engines…: every engine on the loaded log, or on the selected range as a log
of its own, in the background; a dialog shows the figures and puts the chosen engine on screen.

A mixin of :class:`app.gui.main_window.MainWindow`; the scoring is ``core.scoring``'s, as
``imuscope score`` runs it, offline as the window processes a loaded log.
"""

from __future__ import annotations

from functools import partial

from app.gui import backend
from app.gui.workers import AnalysisJob


class EngineScores:
    """Score every engine on what is loaded; use the one chosen (mixin)."""

    def score_engines(self) -> None:
        """Score every engine on the loaded log, or on the selected range; ``scores_shown`` says when."""
        from core.fusion import ENGINES
        from core.scoring import score_engines

        if self.loaded is None:
            return
        loaded = self.loaded
        index = self._range_samples()
        block = loaded.block if index is None else loaded.block.take(index)
        if len(block) < 2:
            self.banner.show_message("The range holds no samples to score the engines on.", "warning")
            return
        start_s, stop_s = (float(block.time_s[0]), float(block.time_s[-1]))
        what = "the whole log" if index is None else f"{start_s:.1f}–{stop_s:.1f} s"
        score = partial(score_engines, names=[self.engine_spec(name, offline=True) for name in ENGINES], profile=backend.zupt_profile(loaded.profile, loaded.zupt_preset),
                        offline=True, zupt=loaded.zupt)
        self._start_job(AnalysisJob("score", block, score, "scores of every engine"), "score",
                        title=f"{loaded.path.name}, {what}")
        self.statusBar().showMessage(f"Scoring every engine on {what}…")

    def _on_scores_done(self, job, scores) -> None:
        from app.gui.score_dialog import ScoreDialog
        from core.truth import has_reference_attitude

        self.statusBar().clearMessage()
        reference = ("against the log's reference" if has_reference_attitude(job.block)
                     else "the log has no reference: where each trajectory ended against its start (for a walk "
                          "back to its start, the loop-closure error)")
        note = (f"Each engine offline, as the window processes a loaded log, with its calibration, the ZUPT "
                f"settings and the engine parameters in use; {reference}. Bold: the best of a column. Double-click an engine to use it.")
        self.score_dialog = ScoreDialog(scores, job.title, note, self)
        self.score_dialog.engine_chosen.connect(self.use_engine)
        self.score_dialog.show()
        self.scores_shown.emit(self.score_dialog)

    def use_engine(self, name: str) -> None:
        """Put ``name`` (or a spec's engine: its parameters are the ones set) in the engine box and
        process with it (as choosing it there does)."""
        from core.fusion.parameters import spec_name

        index = self.engine_box.findData(spec_name(name))
        if index < 0:
            return
        self.engine_box.setCurrentIndex(index)
        self._on_engine_chosen(index)
