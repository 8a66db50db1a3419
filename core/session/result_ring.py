"""A bounded ring of the live pipeline's results, written by one thread, read by another.

The live session (``imuscope.core.session.live_session``) appends the display-frame columns of every
sample the pipeline releases; the window pulls, on its display timer, what is new since the
sequence number it last saw (:meth:`ResultRing.read_since`), the newest ``limit`` rows at most.
A row's sequence number counts every row ever appended, so a reader that fell behind by more
than the ring holds simply gets the newest rows (and can tell how many it missed).
Memory is fixed at construction; reads return copies, never views a writer could change.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ResultRows:
    """Rows ``first_seq`` … ``next_seq - 1`` of a :class:`ResultRing` (copies).

    ``time_s`` (N,) device s; ``values`` (N, C) float, NaN where a row has no value;
    ``index`` column name → position in ``values``. ``missed``: rows older than these that the
    reader asked for but the ring no longer held (or that ``limit`` left out)."""

    first_seq: int
    next_seq: int
    time_s: np.ndarray
    values: np.ndarray
    index: dict
    missed: int = 0

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    def column(self, name: str) -> np.ndarray:
        """One column (N,) (a view into these rows' own copy)."""
        return self.values[:, self.index[name]]

    def as_columns(self, names=None) -> dict[str, np.ndarray]:
        """``{"time_s": (N,), name: (N,) …}`` for every column (or only ``names``)."""
        out = {"time_s": self.time_s}
        for name in self.index if names is None else names:
            out[name] = self.column(name)
        return out

    def since(self, seq: int) -> "ResultRows":
        """Only the rows numbered ``seq`` and later."""
        skip = int(np.clip(seq - self.first_seq, 0, len(self)))
        return ResultRows(
            self.first_seq + skip,
            self.next_seq,
            self.time_s[skip:],
            self.values[skip:],
            self.index,
            self.missed + skip,
        )


class ResultRing:
    """The newest ``capacity`` rows of a time column plus the named float ``columns``."""

    def __init__(self, capacity: int, columns: tuple[str, ...]):
        self.capacity = max(int(capacity), 2)
        self.columns = tuple(dict.fromkeys(columns))
        self.index = {name: i for i, name in enumerate(self.columns)}
        self._time = np.full(self.capacity, np.nan)
        self._values = np.full((self.capacity, len(self.columns)), np.nan)
        self._total = 0  # rows ever appended: the next row's sequence number
        self._lock = threading.Lock()

    @property
    def total_rows(self) -> int:
        """Rows appended so far (the sequence number the next row gets)."""
        return self._total

    def append(self, columns: dict[str, np.ndarray]) -> int:
        """Add N rows: ``columns['time_s']`` (N,) and any of the named columns (absent → NaN;
        unknown names are ignored). Returns the sequence number after them."""
        time_s = np.asarray(columns["time_s"], dtype=float)
        n = time_s.shape[0]
        if n == 0:
            return self._total
        block = np.full((n, len(self.columns)), np.nan)
        for name, i in self.index.items():
            values = columns.get(name)
            if values is not None:
                block[:, i] = values
        skipped = max(
            n - self.capacity, 0
        )  # more rows at once than the ring holds: keep the newest
        with self._lock:
            positions = (self._total + np.arange(skipped, n)) % self.capacity
            self._time[positions] = time_s[skipped:]
            self._values[positions] = block[skipped:]
            self._total += n
            return self._total

    def read_since(self, seq: int, limit: int | None = None) -> ResultRows:
        """The rows numbered ``seq`` and later that the ring still holds, the newest ``limit`` of
        them at most; pass the returned ``next_seq`` next time."""
        with self._lock:
            stop = self._total
            first = max(int(seq), stop - self.capacity, 0)
            if limit is not None:
                first = max(first, stop - max(int(limit), 0))
            positions = np.arange(first, stop) % self.capacity
            return ResultRows(
                first,
                stop,
                self._time[positions],
                self._values[positions],
                self.index,
                missed=max(first - max(int(seq), 0), 0),
            )
