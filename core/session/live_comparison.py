"""A second engine on the live samples (the compare box, live), Qt-free: its estimates matched
by time to the samples the first engine has released.

Both engines get every block the device delivers; an engine with look-ahead (the report's
method holds 5 samples back) releases later than one without, so the two are matched by sample
time, not by position in a block. The live session (``imuscope.core.session.live_session``) runs it in
its worker thread, beside the first engine.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.samples import SampleBlock

HELD_S = 5.0  # estimates older than this behind the newest one asked for are dropped unmatched


class LiveComparison:
    """``process(block)`` feeds the second engine; ``take(time_s)`` returns its attitude and
    position at those sample times (NaN where it has none yet) and forgets what is older."""

    def __init__(self, pipeline, name: str):
        self.pipeline = pipeline
        self.name = name  # the compare box's choice (an engine name)
        self._time_s = np.zeros(0)
        self._quat = np.zeros((0, 4))
        self._pos_m = np.zeros((0, 3))

    def process(self, block: SampleBlock) -> None:
        results = self.pipeline.process(block)
        if len(results):
            self._time_s = np.concatenate([self._time_s, results.time_s])
            self._quat = np.concatenate([self._quat, results.quat])
            self._pos_m = np.concatenate([self._pos_m, results.pos_m])

    def take(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(quat (n, 4), pos_m (n, 3)) at the sample times ``time_s`` (ascending)."""
        time_s = np.asarray(time_s, dtype=float)
        quat = np.full((len(time_s), 4), np.nan)
        pos = np.full((len(time_s), 3), np.nan)
        if len(self._time_s) and len(time_s):
            index = np.clip(np.searchsorted(self._time_s, time_s), 0, len(self._time_s) - 1)
            found = self._time_s[index] == time_s
            quat[found], pos[found] = self._quat[index[found]], self._pos_m[index[found]]
            keep = self._time_s > min(float(time_s[-1]), float(self._time_s[-1]) - HELD_S)
            self._time_s, self._quat, self._pos_m = (
                self._time_s[keep],
                self._quat[keep],
                self._pos_m[keep],
            )
        return quat, pos

    def reset_position(self) -> None:
        reset = getattr(self.pipeline, "reset_position", None)
        if callable(reset):
            reset()
