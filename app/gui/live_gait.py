"""Live, a foot-mounted walk's gait in the status bar: "walking: 55 strides/min · 1.40 m a stride".

A part of the window (``imuscope.app.gui.session``). Every LIVE_GAIT_EVERY_S it finds the strides in the
newest LIVE_GAIT_WINDOW_S of raw samples (``imuscope.core.motion.gait``, as ``imuscope process`` does for a whole
log) and reads their lengths off the positions on screen; the label is empty while the board is
not walking. The stride length needs the stances to hold the position still, so it is only as
good as the stationary detector (the foot preset for a foot; the app offers it when it sees strides).
"""

from __future__ import annotations

import time

import numpy as np
from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.core.motion.gait import log_strides, summarise_gait

LIVE_GAIT_WINDOW_S = 20.0
LIVE_GAIT_EVERY_S = 2.0


class LiveGaitPart(QtCore.QObject):
    """The live gait (``gait``, a imuscope.core.motion.gait summary or None) and its status-bar ``label``."""

    def __init__(self, session, parent=None):
        super().__init__(parent)
        self.session = session
        self.gait = None  # the newest live gait, or None while not walking
        self._due_s = 0.0  # monotonic s of the next look
        self.label = QtWidgets.QLabel(
            "", toolTip="A foot-mounted walk seen live: its strides over the last 20 s"
        )
        self.label.hide()
        session.mode_changed.connect(
            lambda mode: self.label.setVisible(mode == "live" and self.gait is not None)
        )

    def update(self) -> None:
        """Look again if it is time (the status timer calls this while live)."""
        session = self.session
        if session.mode != "live" or session.live is None or time.monotonic() < self._due_s:
            return
        self._due_s = time.monotonic() + LIVE_GAIT_EVERY_S
        self.gait = None
        strides = log_strides(session.live.ring.latest(LIVE_GAIT_WINDOW_S))
        buffer = session.plot_buffer
        if strides.is_gait and buffer.count:
            positions = np.column_stack([buffer.column(f"pos_m_{axis}") for axis in "xyz"])
            self.gait = summarise_gait(strides, buffer.time(), positions)
        gait = self.gait
        self.label.setText(
            ""
            if gait is None
            else f"walking: {gait.cadence_strides_per_min:.0f} strides/min · "
            f"{gait.stride_length_m:.2f} m a stride"
        )
        self.label.setVisible(gait is not None)
