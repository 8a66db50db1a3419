"""The results CSV that ``imuscope process`` writes (interfaces.md, "Results file").

Columns: ``RESULT_COLUMNS`` (time, attitude, gravity-free acceleration, velocity, position,
stationary) then the diagnostics in name order, an (N, 3) diagnostic as three columns
``<stem>_x[_dps]``… (``gyro_bias_dps`` → ``gyro_bias_x_dps``, ``gyro_bias_y_dps``, …).

Numbers are fixed-point (``core.csvformat``, exact decimal rounding, no negative zero): time
1 µs, quaternion 1e-9, acceleration / velocity / position 1e-6 (m/s², m/s, m), other float
diagnostics 1e-6; booleans 0/1. NaN and ±inf are written as an empty cell.
"""

from __future__ import annotations

import gzip
import os

import numpy as np

from core.csvformat import iter_rows
from core.results import RESULT_COLUMNS, Results

# decimals per fixed column: time µs, quaternion 1e-9, acceleration / velocity / position 1e-6
FIXED_DECIMALS = (6, 9, 9, 9, 9, 6, 6, 6, 6, 6, 6, 6, 6, 6, 0)
DIAGNOSTIC_DECIMALS = 6


def diagnostic_columns(results: Results) -> list[tuple[str, np.ndarray, int]]:
    """[(name, (N,) values, decimals)] for the diagnostics, in a stable (name) order; bool
    diagnostics stay bool (written 0/1), others become float."""
    cols = []
    for key in sorted(results.diagnostics):
        value = np.asarray(results.diagnostics[key])
        decimals = 0 if value.dtype == bool else DIAGNOSTIC_DECIMALS
        kind = bool if value.dtype == bool else float
        if value.ndim == 2 and value.shape[1] == 3:
            unit = "_dps" if key.endswith("_dps") else ""
            stem = key[: -len(unit)] if unit else key
            for axis, column in zip("xyz", value.T):
                cols.append((f"{stem}_{axis}{unit}", column.astype(kind), decimals))
        elif value.ndim == 1:
            cols.append((key, value.astype(kind), decimals))
    return cols


def result_columns(results: Results) -> tuple[list[str], list[np.ndarray], list[int]]:
    """(names, (N,) arrays, decimals) of every column of the results CSV, in file order."""
    fixed = [results.time_s, *np.asarray(results.quat).T, *np.asarray(results.lin_acc_mps2).T,
             *np.asarray(results.vel_mps).T, *np.asarray(results.pos_m).T,
             np.asarray(results.stationary, dtype=bool)]
    extra = diagnostic_columns(results)
    names = list(RESULT_COLUMNS) + [name for name, _, _ in extra]
    columns = [np.asarray(c) for c in fixed] + [values for _, values, _ in extra]
    decimals = list(FIXED_DECIMALS) + [d for _, _, d in extra]
    return names, columns, decimals


GZIP_LEVEL = 1  # results can be recomputed: speed first (10 min of results: 3.5× faster than level 6, 12 % larger)


def write_results_csv(results: Results, path, chunk_rows: int = 32768) -> int:
    """Write the results CSV to ``path`` (gzip-compressed when it ends in ``.gz``, as logs may
    be); returns the number of rows."""
    names, columns, decimals = result_columns(results)
    opener = (lambda: gzip.open(path, "wb", compresslevel=GZIP_LEVEL)) if os.fspath(path).endswith(".gz") \
        else (lambda: open(path, "wb"))
    with opener() as out:
        out.write((",".join(names) + "\n").encode())
        if len(results):
            for text in iter_rows(columns, decimals, chunk_rows=chunk_rows):
                out.write(text)
    return len(results)
