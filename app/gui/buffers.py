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

    def clear(self) -> None:
        self._time[:] = np.nan
        self._data[:] = np.nan
        self._head = 0
        self.count = 0

    def append(self, values: dict[str, np.ndarray]) -> None:
        """Add N samples: ``values['time_s']`` (N,) and any of the columns (missing → NaN)."""
        time_s = np.asarray(values["time_s"], dtype=float)
        n = time_s.shape[0]
        if n == 0:
            return
        block = np.full((n, len(self.columns)), np.nan)
        for name, i in self._index.items():
            column = values.get(name)
            if column is not None:
                block[:, i] = column
        if n >= self.capacity:
            time_s, block, n = time_s[-self.capacity:], block[-self.capacity:], self.capacity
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
