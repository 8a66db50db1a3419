"""CSV rows from numeric columns, fast: fixed-point text by vectorised integer arithmetic.

    format_rows(columns, decimals, negative_zero=False, chunk_rows=32768) -> bytes

``columns`` is a list of N-long 1-D arrays, one per CSV column; ``decimals[j]`` the number of
digits after the point for column ``j``. Every row ends with ``\\n``; cells are joined by ``,``.

What a cell holds, by the column's dtype:

- **float**: the value rounded to ``decimals[j]`` places exactly as Python's ``f"{v:.{d}f}"``
  rounds it (correct rounding of the binary value, ties to even), so ``float(cell)`` is the
  value rounded to that many decimals. ``d = 0`` prints no point (``"3"``). NaN **and ±inf are
  written as an empty cell** (the project's logs and results mean "no value" by an empty cell;
  an infinity is never a measurement).
- **int / uint / bool**: the integer (bool → ``0``/``1``), followed by ``d`` zeros after a
  point when ``decimals[j] > 0``.
- **bytes** (``S``) or **str** (``U``, encoded as UTF-8): the text as it is (``decimals[j]`` is
  ignored, pass ``None``). NUL bytes are dropped. A cell holding ``,``, ``\\n`` or ``\\r`` raises
  ``ValueError`` — it would break the row; sanitise text before.

Negative zero: a value that rounds to zero is written without a sign (``-0.0001`` with 3
decimals → ``"0.000"``, and ``-0.0`` → ``"0.000"``) unless ``negative_zero=True``, which gives
printf's text (``"-0.000"``; what ``"%.3f" % -0.0001`` prints) — the CSV v1 log writer uses that to
keep its output byte for byte.

How (why it is fast): each float becomes a scaled int64 ``round(|v|·10^d)``; values whose
product ``|v|·10^d`` lies within a few ulps of a rounding tie, or beyond 2^52, are rounded by
Python's own formatting instead (rare; this is what makes the result exact). The digits come
from lookup tables of 1–4-digit groups packed as little-endian uint64 words (the integer part's
table suppresses leading zeros and carries the sign), so a cell is a handful of uint64 "pieces",
each at a fixed byte offset of a fixed-width row. Pieces are shifted and ORed into the row's
8-byte words, constants (``.``, ``,``, ``\\n``) come from a template, and the NUL padding that
makes every row the same width is removed at the end by one ``bytes.translate`` call. Values too
large for int64 after scaling (|v|·10^d ≥ 2^63) make that column fall back to Python's
formatting for the chunk (correct, slow). Fewer than ``_SMALL_ROWS`` rows (a live recorder's
blocks) are formatted by Python's printf directly: the same text, without numpy's per-call cost.

Speed (``benchmarks/bench_csv.py``, 900k rows × 15 columns, one core): ~1.6–1.9 M rows/s, against
~0.13 M for Python %-formatting and ~0.11 M for ``numpy.savetxt``. About a third of the time is
the final ``translate`` (the NUL padding, ~250 ns a row); the rest is ~10–20 numpy passes a cell.
A compiled formatter (C, 4–5 M rows/s) was measured and dropped: on the whole ``imuscope
process`` of an hour-long log it saved 0.7 CPU seconds (``benchmarks/bench_compiled_parts.py``;
docs/compiled-parts.md).
"""

from __future__ import annotations

import numpy as np

from imuscope.core.logs.csvfields import _assemble, _field, _Pool, python_cell

__all__ = ["format_rows", "iter_rows", "write_rows", "python_cell"]

_MAX_DECIMALS = 18
_SMALL_ROWS = 200  # fewer rows are formatted by Python (same text; measured crossover ~250 rows)


def format_rows(columns, decimals, negative_zero: bool = False, chunk_rows: int = 32768) -> bytes:
    """CSV text of the rows (see the module docstring); ``b""`` for zero rows.

    columns   list of (N,) arrays: float, int, bool, or bytes/str
    decimals  list of ints (digits after the point), one per column; ``None`` for text
    """
    return b"".join(iter_rows(columns, decimals, negative_zero, chunk_rows))


def iter_rows(columns, decimals, negative_zero: bool = False, chunk_rows: int = 32768):
    """Like :func:`format_rows`, the text of each chunk of ``chunk_rows`` rows in turn (``bytes``
    or ``bytearray``), to write each as it comes without joining them first. Bad arguments raise
    at the call, not later."""
    columns = _checked(columns, decimals)
    if chunk_rows < 1:
        raise ValueError(f"chunk_rows must be positive, not {chunk_rows}")
    return _chunks(columns, list(decimals), negative_zero, chunk_rows)


def write_rows(file, columns, decimals, negative_zero: bool = False) -> int:
    """The text of :func:`format_rows` written to ``file`` (a binary file, e.g. ``open(path,
    "wb", buffering=0)``) chunk by chunk, without joining it first; returns the bytes written."""
    columns = _checked(columns, decimals)
    return sum(
        _write_all(file, text) for text in _chunks(columns, list(decimals), negative_zero, 32768)
    )


def _write_all(file, text) -> int:
    view = memoryview(text)
    written = 0
    while view:  # an unbuffered write may take part of it
        step = file.write(view)
        written += step
        view = view[step:]
    return written


def _chunks(columns, decimals, negative_zero: bool, chunk_rows: int):
    n = len(columns[0])
    if n < _SMALL_ROWS:  # a few rows (a live recorder's block): per-call numpy overhead dominates
        if n:
            yield _small_rows(columns, decimals, negative_zero)
        return
    length = max(1, min(n, chunk_rows))
    work, pieces = _Pool(length), _Pool(length)
    with np.errstate(invalid="ignore", over="ignore"):
        for start in range(0, n, chunk_rows):
            stop = min(n, start + chunk_rows)
            fields = [
                _field(np.ascontiguousarray(c[start:stop]), d, negative_zero, work, pieces)
                for c, d in zip(columns, decimals)
            ]
            text = _assemble(fields, stop - start, work)
            work.release()
            pieces.release()
            yield text


def _small_rows(columns, decimals, negative_zero: bool) -> bytes:
    """The same text the slow way, with Python's formatting: one printf row format per row
    (NaN/inf written as ``nan`` and emptied after), or cell by cell when that would be wrong."""
    lists, formats = [], []
    cell_by_cell = False
    for column, places in zip(columns, decimals):
        kind = column.dtype.kind
        if kind in "SU":
            texts = [v.decode("utf-8") if isinstance(v, bytes) else v for v in column.tolist()]
            texts = [t.replace("\0", "") for t in texts]
            for row, text in enumerate(texts):
                if "," in text or "\n" in text or "\r" in text:
                    raise ValueError(
                        f"text cell {text!r} (row {row}) holds a comma or line break: it would break the row"
                    )
            cell_by_cell |= any(
                t in ("nan", "inf", "-inf") for t in texts
            )  # would be emptied with the NaNs
            lists.append(texts)
            formats.append("%s")
        elif kind in "biu":
            lists.append([int(v) for v in column.tolist()])
            formats.append("%d" + ("." + "0" * places if places else ""))
        else:
            values = column.astype(np.float64, copy=False).tolist()
            if not negative_zero:  # printf keeps the sign of a value rounding to zero: not wanted
                smallest = -(10.0**-places)
                cell_by_cell |= any(smallest <= v <= 0.0 for v in values)
            lists.append(values)
            formats.append(f"%.{places}f")
    if cell_by_cell:
        return _cells_rows(columns, decimals, negative_zero)
    row_format = ",".join(formats)
    text = "\n" + "\n".join([row_format % row for row in zip(*lists)]) + "\n"
    if "n" in text:  # nan, inf, -inf (only whole cells can read so: text cells are not "nan")
        for word in ("-inf", "inf", "nan"):
            for _ in range(2):  # adjacent cells share a delimiter: two passes empty them all
                for left, right in ((",", ","), ("\n", ","), (",", "\n"), ("\n", "\n")):
                    text = text.replace(left + word + right, left + right)
    return text[1:].encode("utf-8")


def _cells_rows(columns, decimals, negative_zero: bool) -> bytes:
    cells = []
    for column, places in zip(columns, decimals):
        kind = column.dtype.kind
        if kind in "SU":
            texts = [
                (v.decode("utf-8") if isinstance(v, bytes) else v).replace("\0", "")
                for v in column.tolist()
            ]
        elif kind in "biu":
            suffix = "." + "0" * places if places else ""
            texts = [f"{int(v)}{suffix}" for v in column.tolist()]
        else:
            texts = [
                python_cell(v, places, negative_zero)
                for v in column.astype(np.float64, copy=False).tolist()
            ]
        cells.append(texts)
    return ("\n".join(map(",".join, zip(*cells))) + "\n").encode("utf-8")


def _checked(columns, decimals) -> list[np.ndarray]:
    columns = [np.asarray(c) for c in columns]
    if len(decimals) != len(columns):
        raise ValueError(f"{len(columns)} columns but {len(decimals)} decimals")
    if not columns:
        raise ValueError("no columns")
    n = len(columns[0])
    for j, (column, places) in enumerate(zip(columns, decimals)):
        if column.ndim != 1 or len(column) != n:
            raise ValueError(f"column {j} has shape {column.shape}, expected ({n},)")
        kind = column.dtype.kind
        if kind in "SU":
            continue
        if kind not in "biuf":
            raise TypeError(
                f"column {j} of dtype {column.dtype} cannot be formatted (numbers, bool or text)"
            )
        if not isinstance(places, (int, np.integer)) or not 0 <= places <= _MAX_DECIMALS:
            raise ValueError(
                f"column {j}: decimals must be an int 0…{_MAX_DECIMALS}, not {places!r}"
            )
    return columns
