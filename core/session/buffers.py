"""Fixed-size rolling buffers for the live plots (Qt-free).

Samples are written twice, at i and i + capacity, so the newest ``capacity`` samples are always
one contiguous slice: the plots get views, never copies, and appending costs O(new samples).
"""

from __future__ import annotations

import numpy as np


class RollingColumns:
    """The newest ``capacity`` samples of a time column plus named float columns."""

    def __init__(self, capacity: int, columns: tuple[str, ...]):
        self.capacity = max(int(capacity), 2)
        self.columns = tuple(columns)
        self._index = {name: i for i, name in enumerate(self.columns)}
        self._time = np.full(2 * self.capacity, np.nan)
        self._data = np.full((2 * self.capacity, len(self.columns)), np.nan)
        self._head = 0  # next write position in [0, capacity)
        self.count = 0  # valid samples, ≤ capacity
        self._rows_index = None  # the result rows' column index last seen (append_rows) …
        self._rows_map = (np.zeros(0, int), np.zeros(0, int))  # … and where its columns go here

    def clear(self) -> None:
        self._time[:] = np.nan
        self._data[:] = np.nan
        self._head = 0
        self.count = 0

    def append(self, values: dict[str, np.ndarray], break_gaps_s: float | None = None) -> None:
        """Add N samples: ``values['time_s']`` (N,) and any of the columns (missing → NaN).

        With ``break_gaps_s``, a silence longer than that (before or inside the new samples) gets a
        row of NaN, so the plots show a gap instead of a straight line across it.
        """
        time_s = np.asarray(values["time_s"], dtype=float)
        n = time_s.shape[0]
        if n == 0:
            return
        block = np.full((n, len(self.columns)), np.nan)
        for name, i in self._index.items():
            column = values.get(name)
            if column is not None:
                block[:, i] = column
        self._append_block(time_s, block, break_gaps_s)

    def append_rows(self, rows, break_gaps_s: float | None = None) -> None:
        """Add the rows of a ``imuscope.core.session.result_ring.ResultRows`` (the columns this buffer
        keeps, by name; one the rows lack: NaN), as :meth:`append` does."""
        n = len(rows)
        if n == 0:
            return
        if self._rows_index is not rows.index:  # the same ring gives the same index each time
            mine = [i for i, name in enumerate(self.columns) if name in rows.index]
            self._rows_map = (
                np.array(mine, dtype=int),
                np.array([rows.index[self.columns[i]] for i in mine], dtype=int),
            )
            self._rows_index = rows.index
        mine, theirs = self._rows_map
        block = np.full((n, len(self.columns)), np.nan)
        block[:, mine] = rows.values[:, theirs]
        self._append_block(np.asarray(rows.time_s, dtype=float), block, break_gaps_s)

    def _append_block(
        self, time_s: np.ndarray, block: np.ndarray, break_gaps_s: float | None
    ) -> None:
        n = time_s.shape[0]
        if break_gaps_s is not None:
            previous = self._time[(self._head - 1) % self.capacity] if self.count else time_s[0]
            before = np.concatenate([[previous], time_s[:-1]])
            gaps = np.flatnonzero(time_s - before > break_gaps_s)
            if gaps.size:
                # mid-silence, so that even after peak decimation the break has a time bin of its own
                time_s = np.insert(time_s, gaps, 0.5 * (before[gaps] + time_s[gaps]))
                block = np.insert(block, gaps, np.nan, axis=0)
                n = time_s.shape[0]
        if n >= self.capacity:
            time_s, block, n = time_s[-self.capacity :], block[-self.capacity :], self.capacity
        cap = self.capacity
        positions = (self._head + np.arange(n)) % cap
        self._time[positions] = time_s
        self._time[positions + cap] = time_s
        self._data[positions] = block
        self._data[positions + cap] = block
        self._head = int((self._head + n) % cap)
        self.count = min(self.count + n, cap)

    def _window(self) -> slice:
        end = self._head + self.capacity
        return slice(end - self.count, end)

    def time(self) -> np.ndarray:
        """Times of the buffered samples, oldest first (a view)."""
        return self._time[self._window()]

    def column(self, name: str) -> np.ndarray:
        """One column, oldest first (a view)."""
        return self._data[self._window(), self._index[name]]


def peak_decimate(
    time_s: np.ndarray, columns: list[np.ndarray], bin_s: float, max_points_per_bin: int = 2
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Reduce curves for drawing: per time bin of ``bin_s`` seconds, its minimum then maximum.

    A curve drawn through (min, max) pairs per pixel column looks the same as the full-rate
    curve (every peak stays), at a fraction of the points. Bins are aligned to whole multiples
    of ``bin_s`` in absolute time, so a scrolling window does not make the envelope shimmer.
    NaN means "no value" and is ignored inside a bin; a bin with no value stays NaN (a gap).
    ``time_s`` (N,) non-decreasing; each column (N,); returns (times (M,), columns (M,)), with
    the data unchanged when it already has at most ``max_points_per_bin`` samples per bin.
    """
    time_s = np.asarray(time_s, dtype=float)
    n = time_s.shape[0]
    if n < 2 or bin_s <= 0 or not np.isfinite(bin_s):
        return time_s, list(columns)
    span = time_s[-1] - time_s[0]
    if n <= max_points_per_bin * (span / bin_s + 1):
        return time_s, list(columns)
    bins = np.floor(time_s / bin_s)
    starts = np.flatnonzero(np.r_[True, bins[1:] != bins[:-1]])
    times = np.repeat(time_s[starts], 2)
    out = []
    for values in columns:
        values = np.asarray(values, dtype=float)
        pair = np.empty((starts.shape[0], 2))
        pair[:, 0] = np.fmin.reduceat(values, starts)  # fmin/fmax skip NaN unless all are NaN
        pair[:, 1] = np.fmax.reduceat(values, starts)
        out.append(pair.reshape(-1))
    return times, out
