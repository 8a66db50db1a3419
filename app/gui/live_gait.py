"""Live, a foot-mounted walk's gait in the status bar: "walking: 55 strides/min · 1.40 m a stride".

A mixin of :class:`app.gui.main_window.MainWindow`. Every LIVE_GAIT_EVERY_S it finds the strides in
the newest LIVE_GAIT_WINDOW_S of raw samples (``core.gait``, as ``imuscope process`` does for a
whole log) and reads their lengths off the positions on screen; the label is empty while the board
is not walking. The stride length needs the stances to hold the position still, so it is only as
good as the stationary detector (the foot preset for a foot; the app offers it when it sees strides).
"""

from __future__ import annotations

import time

import numpy as np

from core.gait import log_strides, summarise_gait

LIVE_GAIT_WINDOW_S = 20.0
LIVE_GAIT_EVERY_S = 2.0


class LiveGait:
    """The live gait label (mixin)."""

    _live_gait_due_s = 0.0

    def _update_live_gait(self) -> None:
        if time.monotonic() < self._live_gait_due_s:
            return
        self._live_gait_due_s = time.monotonic() + LIVE_GAIT_EVERY_S
        self.live_gait = None
        strides = log_strides(self.live.ring.latest(LIVE_GAIT_WINDOW_S))
        if strides.is_gait and self.plot_buffer.count:
            positions = np.column_stack([self.plot_buffer.column(f"pos_m_{axis}") for axis in "xyz"])
            self.live_gait = summarise_gait(strides, self.plot_buffer.time(), positions)
        gait = self.live_gait
        self.gait_label.setText("" if gait is None else f"walking: {gait.cadence_strides_per_min:.0f} strides/min · "
                                                          f"{gait.stride_length_m:.2f} m a stride")
        self.gait_label.setVisible(gait is not None)
