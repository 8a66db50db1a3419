"""The automatic detector live: the stream classified as it goes, the INS run when it suits.

A part of the window (``imuscope.app.gui.session``). While a device is live, the newest raw samples go to
``imuscope.core.ins.live.LiveMountingWatcher`` (the streaming classifier of ``imuscope.core.ins.live_mounting``). When it takes the stream for something new, the banner says
so; with the engine box on "default" and the ZUPT menu on "Automatic", a stream taken for a
foot-mounted walk then runs the causal INS (``imuscope.core.ins.live.LiveInsPipeline``), and one taken
for something else goes back to the attitude engine. The live view also draws the INS's 2σ
ellipse at the board (imuscope.app.gui.uncertainty_view) while its results carry a σ.
"""

from __future__ import annotations

import numpy as np
from pyqtgraph.Qt import QtCore

TOPIC = "live-mounting"
SHOWN_S = 10.0  # the banner's news is taken back after this long: the live advice (compass, foot) waits for a free banner


TICK_MS = 50  # the ellipse follows the board at this rate; the classifier is fed every CLASSIFY_TICKS ticks
CLASSIFY_TICKS = 10


class LiveAutoPart(QtCore.QObject):
    """The live classifier and what it changes (module docstring)."""

    def __init__(self, session, scene, restart_pipeline, newest):
        """``restart_pipeline()``: builds the live pipeline again on the session's choices;
        ``newest()``: the live view's newest state ({"pos": m ENU as drawn, …})."""
        super().__init__(session)
        self.session, self.scene, self._restart, self._newest = (
            session,
            scene,
            restart_pipeline,
            newest,
        )
        self.watcher = None
        self._fed_to_s: float | None = None
        self._ticks = 0
        self._retract = QtCore.QTimer(
            self,
            singleShot=True,
            interval=int(SHOWN_S * 1000),
            timeout=lambda: session.banner.retract(TOPIC),
        )
        self._timer = QtCore.QTimer(self, interval=TICK_MS, timeout=self._tick)
        session.mode_changed.connect(self._on_mode)

    def _on_mode(self, mode: str) -> None:
        """A new live stream is classified afresh; a replay draws its own ellipse."""
        from imuscope.core.ins.live import LiveMountingWatcher

        self.watcher = LiveMountingWatcher() if mode == "live" else None
        self._fed_to_s = None
        self.session.live_kind = None
        self.session.banner.retract(TOPIC)
        if mode == "live":
            self._timer.start()
        else:
            self._timer.stop()
        if mode != "replay":
            self.scene.uncertainty.hide()

    def _tick(self) -> None:
        session = self.session
        if session.mode != "live" or session.live is None:
            return
        pipeline = getattr(getattr(session, "live_session", None), "pipeline", None)
        sd, pos = getattr(pipeline, "last_sd_m", None), (self._newest() or {}).get("pos")
        if (
            sd is not None and pos is not None
        ):  # the causal INS's σ at the board (imuscope.core.ins.live)
            self.scene.uncertainty.show(pos, sd)
        else:
            self.scene.uncertainty.hide()
        self._ticks += 1
        settings = session.settings
        if self._ticks % CLASSIFY_TICKS or not (settings.zupt and settings.zupt_preset == "auto"):
            return  # a detector chosen: nothing automatic to say or do
        block = session.live.ring.latest(30.0)
        if self._fed_to_s is not None:
            block = block.take(np.flatnonzero(block.time_s > self._fed_to_s))
        if not len(block):
            return
        self._fed_to_s = float(block.time_s[-1])
        change = self.watcher.feed(block)
        if change is not None:
            self._changed_mind(change)

    def _changed_mind(self, change: dict) -> None:
        from imuscope.core.ins.live import INS_KINDS

        session = self.session
        automatic = session.settings.zupt and session.settings.zupt_preset == "auto"
        was_ins = (
            session.live_kind in INS_KINDS and automatic and session.settings.engine == "default"
        )
        session.live_kind = change["kind"]
        now_ins = change["kind"] in INS_KINDS and automatic and session.settings.engine == "default"
        first = change["was"] is None
        # the classifier's reason says, on a change of mind, what it took the stream for before
        said = (
            f"Automatic detector, after {change['seen_s']:.0f} s live: {change['kind']} ({change['reason']})"
            if first
            else f"Automatic detector, live: {change['reason']}"
        )
        if now_ins != was_ins:
            said += (
                ": the INS runs from now on (causal, no smoother; its position starts again here)"
                if now_ins
                else ": back to the attitude engine"
            )
            self._restart()
        banner = session.banner
        if (
            banner.isVisible()
            and banner.topic not in ("", TOPIC)
            and (banner.action_button.isVisible() or banner.kind != "info")
        ):
            session.status.showMessage(
                said + ".", 15000
            )  # an offer or a warning on show keeps the banner
        else:
            banner.show_message(said + ".", "info", topic=TOPIC)
            self._retract.start()
