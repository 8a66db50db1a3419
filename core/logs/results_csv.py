"""The results CSV that ``imuscope process`` writes (interfaces.md, "Results file").

Columns: ``RESULT_COLUMNS`` (time, attitude, gravity-free acceleration, velocity, position,
stationary) then the diagnostics in name order, an (N, 3) diagnostic as three columns
``<stem>_x[_dps]``… (``gyro_bias_dps`` → ``gyro_bias_x_dps``, ``gyro_bias_y_dps``, …).

Numbers are fixed-point (``imuscope.core.logs.csvformat``, exact decimal rounding, no negative zero): time
1 µs, quaternion 1e-9, acceleration / velocity / position 1e-6 (m/s², m/s, m), other float
diagnostics 1e-6; booleans 0/1. NaN and ±inf are written as an empty cell.
"""

from __future__ import annotations

import gzip
import os
import queue
import threading

import numpy as np

from imuscope.core.logs.csvformat import iter_rows, write_rows
from imuscope.core.logs.results import RESULT_COLUMNS, Results

# decimals per fixed column: time µs, quaternion 1e-9, acceleration / velocity / position 1e-6
FIXED_DECIMALS = (6, 9, 9, 9, 9, 6, 6, 6, 6, 6, 6, 6, 6, 6, 0)
DIAGNOSTIC_DECIMALS = 6
ENU_DIAGNOSTICS = {"pos_sd_m": ("pos_sd_e_m", "pos_sd_n_m", "pos_sd_u_m")}
"""(N, 3) diagnostics in the world frame, named by ENU axis: the INS's position standard
deviation, m (optional columns of the results file: interfaces.md)."""


def diagnostic_columns(results: Results) -> list[tuple[str, np.ndarray, int]]:
    """[(name, (N,) values, decimals)] for the diagnostics, in a stable (name) order; bool
    diagnostics stay bool (written 0/1), others become float."""
    cols = []
    for key in sorted(results.diagnostics):
        value = np.asarray(results.diagnostics[key])
        decimals = 0 if value.dtype == bool else DIAGNOSTIC_DECIMALS
        kind = bool if value.dtype == bool else float
        if value.ndim == 2 and value.shape[1] == 3 and key in ENU_DIAGNOSTICS:
            for name, column in zip(ENU_DIAGNOSTICS[key], value.T):
                cols.append((name, column.astype(kind), decimals))
        elif value.ndim == 2 and value.shape[1] == 3:
            unit = "_dps" if key.endswith("_dps") else ""
            stem = key[: -len(unit)] if unit else key
            for axis, column in zip("xyz", value.T):
                cols.append((f"{stem}_{axis}{unit}", column.astype(kind), decimals))
        elif value.ndim == 1:
            cols.append((key, value.astype(kind), decimals))
    return cols


def result_columns(results: Results) -> tuple[list[str], list[np.ndarray], list[int]]:
    """(names, (N,) arrays, decimals) of every column of the results CSV, in file order."""
    fixed = [
        results.time_s,
        *np.asarray(results.quat).T,
        *np.asarray(results.lin_acc_mps2).T,
        *np.asarray(results.vel_mps).T,
        *np.asarray(results.pos_m).T,
        np.asarray(results.stationary, dtype=bool),
    ]
    extra = diagnostic_columns(results)
    names = list(RESULT_COLUMNS) + [name for name, _, _ in extra]
    columns = [np.asarray(c) for c in fixed] + [values for _, values, _ in extra]
    decimals = list(FIXED_DECIMALS) + [d for _, _, d in extra]
    return names, columns, decimals


GZIP_LEVEL = 1  # results can be recomputed: speed first (10 min of results: 3.5× faster than level 6, 12 % larger)


def _open_for_writing(path, named=None):
    """gzip when the file's name (``named``, else ``path``) ends in ``.gz``, else an unbuffered
    file (the formatter writes whole blocks)."""
    if os.fspath(named or path).endswith(".gz"):
        return gzip.open(path, "wb", compresslevel=GZIP_LEVEL)
    return open(path, "wb", buffering=0)


def _write_columns(out, columns, decimals, chunk_rows: int) -> None:
    if isinstance(out, gzip.GzipFile):
        for text in iter_rows(columns, decimals, chunk_rows=chunk_rows):
            out.write(text)
    else:
        write_rows(out, columns, decimals)


def _header(names) -> bytes:
    return (",".join(names) + "\n").encode()


def write_results_csv(results: Results, path, chunk_rows: int = 32768) -> int:
    """Write the results CSV to ``path`` (gzip-compressed when it ends in ``.gz``, as logs may
    be); returns the number of rows."""
    names, columns, decimals = result_columns(results)
    with _open_for_writing(path) as out:
        out.write(_header(names))
        if len(results):
            _write_columns(out, columns, decimals, chunk_rows)
    return len(results)


class _Joined:
    """Results added chunk by chunk, copied into arrays sized for ``expected`` rows as they come.
    A part holding all the rows at once (an offline run's) is kept as it is, without a copy;
    rows beyond ``expected``, or with other columns, are joined at the end."""

    def __init__(self, expected: int):
        self.expected = expected
        self.arrays: dict | None = None  # _fields' name → (expected, …) array
        self.filled = 0
        self.extra: list[Results] = []  # after the arrays' rows, in order

    def add(self, part: Results) -> None:
        n, fields = len(part), _fields(part)
        if self.arrays is None and not self.extra and n < self.expected:
            self.arrays = {
                name: np.empty((self.expected, *np.shape(value)[1:]), np.asarray(value).dtype)
                for name, value in fields.items()
            }
        fits = (
            self.arrays is not None
            and self.filled + n <= self.expected
            and fields.keys() == self.arrays.keys()
        )
        if self.extra or not fits:
            self.extra.append(part)
            return
        for name, value in fields.items():
            self.arrays[name][self.filled : self.filled + n] = value
        self.filled += n

    def joined(self) -> Results:
        head = []
        if self.arrays is not None:
            values = {name: array[: self.filled] for name, array in self.arrays.items()}
            diagnostics = {
                name[len("diagnostics.") :]: values.pop(name)
                for name in list(values)
                if name.startswith("diagnostics.")
            }
            head = [Results(**values, diagnostics=diagnostics)]
        return Results.concat(head + self.extra)


def _fields(results: Results) -> dict:
    """Every array of ``results`` by name, its diagnostics as ``diagnostics.<name>``."""
    values = {
        name: getattr(results, name)
        for name in ("time_s", "quat", "lin_acc_mps2", "vel_mps", "pos_m", "stationary")
    }
    values.update({f"diagnostics.{name}": value for name, value in results.diagnostics.items()})
    return values


class ResultsCsvWriter:
    """The results CSV written on a thread of its own while the pipeline computes the next rows
    (``imuscope.core.motion.pipeline.stream_block``). The file's writes and the formatter's numpy passes over whole
    columns release the GIL, so a second core takes on part of the file's cost.

        with ResultsCsvWriter(path, keep_rows=len(block)) as writer:
            stream_block(block, writer.put, engine)
        writer.rows, writer.results  # rows written; all of them as one Results

    ``keep_rows``: the rows expected; the writer then also joins them into ``results``, on its
    own thread (an hour's rows are ~160 MB to copy).

    The rows go to ``<path>.part``, which becomes ``path`` only when every row is written: a run
    that fails leaves an older file of that name as it was. A character device or a FIFO at
    ``path`` (/dev/null, a pipe) is written into instead (``imuscope.core.files.outputs``); a folder, a
    block device or a socket there is an OSError. An error of the writer (a full disk)
    is raised by the next ``put`` or by the end of the ``with``.
    """

    _DONE = object()  # the end of the rows, in the queue

    def __init__(
        self, path, keep_rows: int | None = None, chunk_rows: int = 32768, pending_chunks: int = 4
    ):
        from imuscope.core.files.outputs import STREAM, output_target

        self.path = os.fspath(path)
        self._kept = _Joined(keep_rows) if keep_rows is not None else None
        # a device or a FIFO (/dev/null, a pipe) is written into: it has no name to move a file onto
        self._streamed = output_target(self.path) == STREAM
        self.partial_path = self.path if self._streamed else self.path + ".part"
        self.chunk_rows = chunk_rows
        self.rows = 0
        self._names = None
        self._error: BaseException | None = None
        self._queue: queue.Queue = queue.Queue(maxsize=pending_chunks)  # bounds the memory held
        self._closed = False
        self._out = _open_for_writing(self.partial_path, named=self.path)
        self._thread = threading.Thread(target=self._run, name="results-csv", daemon=True)
        self._thread.start()

    def put(self, results: Results) -> None:
        """Queue ``results`` (the next rows, in order) to be written."""
        self._raise_error()
        self._queue.put(results)

    def _raise_error(self):
        if self._error is not None:
            raise self._error

    def _run(self):
        try:
            while (results := self._queue.get()) is not self._DONE:
                self._write(results)
        except BaseException as error:  # handed to the pipeline's thread (put / close)
            self._error = error
            while self._queue.get() is not self._DONE:  # let a blocked put() go on to see it
                pass

    def _write(self, results: Results):
        names, columns, decimals = result_columns(results)
        if self._names is None:
            self._names = names
            self._out.write(_header(names))
        elif names != self._names:
            raise ValueError(
                f"{self.path}: the rows' columns changed mid-file: {names} after {self._names}"
            )
        _write_columns(self._out, columns, decimals, self.chunk_rows)
        self.rows += len(results)
        if self._kept is not None:
            self._kept.add(results)

    @property
    def results(self) -> Results:
        """Every row written, as one Results (needs ``keep_rows``; after the end)."""
        if self._kept is None:
            raise ValueError("the writer keeps no rows: give keep_rows")
        return self._kept.joined()

    def close(self) -> int:
        """Wait for every queued row to be written, then give the file its name; returns the rows."""
        if self._closed:
            return self.rows
        self._closed = True
        self._queue.put(self._DONE)
        self._thread.join()
        try:
            if self._error is None and self._names is None:
                self._out.write(_header(result_columns(Results.empty())[0]))
            self._out.close()
        except BaseException as error:
            self._error = self._error or error
        if self._error is not None:
            self._discard()
            raise self._error
        if not self._streamed:
            os.replace(self.partial_path, self.path)
        return self.rows

    def abandon(self) -> None:
        """Stop without giving the file its name (the pipeline failed): the partial file goes."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(self._DONE)
        self._thread.join()
        try:
            self._out.close()
        except OSError:
            pass  # the pipeline's own error is the one to report
        self._discard()

    def _discard(self):
        if self._streamed:
            return  # never remove a device node or a FIFO
        try:
            os.remove(self.partial_path)
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, kind, error, traceback):
        if kind is None:
            self.close()
        else:
            self.abandon()
        return False
