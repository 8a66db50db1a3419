"""A second engine on the live samples (the compare box, live): the choice, and its trajectory
and attitude in the 3D view.

The engine itself (:class:`imuscope.core.session.live_comparison.LiveComparison`, Qt-free) runs in the
live session's worker thread beside the first (``imuscope.core.session.live_session``), which puts its
attitude and positions into the result rows; this part chooses it, builds it and draws it.
"""

from __future__ import annotations

import numpy as np
from pyqtgraph.Qt import QtCore

from imuscope.app.gui.compare_choices import DEFAULTS_TRAIL
from imuscope.core.session.live_comparison import LiveComparison

__all__ = ["LiveComparePart", "LiveComparison"]


class LiveComparePart(QtCore.QObject):
    """The compare box while live: a second engine on the same samples, its trajectory beside the
    first in the 3D view and its attitude dashed in the attitude plot. The live session runs it;
    the live view asks this part to draw it (``show``) and to restart it with its own pipeline."""

    chosen = QtCore.Signal()  # another engine is compared live (or none)

    def __init__(self, session, scene, compare_choice):
        """``scene``: the 3D view; ``compare_choice``: the compare box (its first entry: none)."""
        super().__init__(compare_choice)
        self.session, self.scene, self.compare_choice = session, scene, compare_choice
        self.comparison: LiveComparison | None = None
        self.newest_quat: np.ndarray | None = None  # the compared engine's newest attitude
        self.choice = ""  # the compare box's live choice: an engine name, DEFAULTS_TRAIL or ""

    def forget(self) -> None:
        """A new connection (or none): compare nothing until asked."""
        self.choice = ""
        self._hand_over(None)
        self.scene.set_compare_trail(None)
        self.scene.set_compare_pose(None)

    def set_choice(self, choice: str) -> bool:
        """Run engine ``choice`` beside the one in use ("" or an engine that needs the whole
        recording: none); False when it cannot run live."""
        from imuscope.core.session import backend

        causal = bool(choice) and (
            choice == DEFAULTS_TRAIL
            or choice in backend.engine_names()
            and backend.engine_is_causal(choice)
        )
        if choice and not causal:
            self.session.status.showMessage(
                f"compare: {choice} needs the whole log, so it is offered on replays only", 5000
            )
        self.choice = choice if causal else ""
        self.restart()
        self.chosen.emit()
        return causal or not choice

    def spec(self) -> str:
        """The spec the compared engine runs live ("" when none is compared): the engine chosen
        with its parameters, or the engine in use on its defaults."""
        from imuscope.core.session import backend

        if self.choice == DEFAULTS_TRAIL:
            return backend.engine_to_tune(self.session.settings.engine, offline=False) or ""
        return self.session.engine_spec(self.choice, offline=False) if self.choice else ""

    def restart(self) -> None:
        """The second engine from the start (a new connection, engine, detector or setting)."""
        from imuscope.core.session import backend

        session = self.session
        self._hand_over(None)
        self.newest_quat = None
        if session.mode != "live" or session.live is None or not self.choice:
            self.scene.set_compare_trail(None)
            self.scene.set_compare_pose(None)
            return
        live = session.live
        pipeline = backend.make_live_pipeline(
            self.spec(),
            session.settings.zupt,
            live.attach.profile_header,
            session.zupt_spec(),
            live.event_interval_s,
        )
        self._hand_over(LiveComparison(pipeline, self.choice))

    def _hand_over(self, comparison) -> None:
        """Run ``comparison`` (or none) in the live session from its next step."""
        self.comparison = comparison
        if self.session.live_session is not None:
            self.session.live_session.set_comparison(comparison)

    def failed(self, text: str) -> None:
        """The live session dropped the compared engine (it raised): say so, compare nothing."""
        self.session.banner.show_message(text, "warning")
        self.set_choice("")
        self.compare_choice.setCurrentIndex(0)

    def show(self, trail_buffer) -> None:
        """Its trajectory and its attitude (an outline around the board) in the 3D view."""
        if self.comparison is None:
            self.scene.set_compare_pose(None)
            return
        self.scene.set_compare_pose(self.newest_quat)
        self.scene.set_compare_trail(
            np.column_stack([trail_buffer.column(f"cmp_pos_m_{a}") for a in "xyz"])
        )
