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
formatting for the chunk (correct, slow).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["format_rows", "python_cell"]

_TIE_MARGIN = 2.0**-51  # relative: 4× the worst rounding error of one float multiplication
_EXACT_LIMIT = 2.0**52  # above this |v|·10^d the float product has no fractional bits left
_INT64_MAX = np.iinfo(np.int64).max
_MAX_DECIMALS = 18


def python_cell(value: float, decimals: int, negative_zero: bool = False) -> str:
    """One cell the slow way (the reference this module matches): ``f"{value:.{decimals}f}"``,
    NaN/inf → "", and no sign on a value that rounds to zero unless ``negative_zero``."""
    if value != value or value in (float("inf"), float("-inf")):
        return ""
    text = f"{value:.{decimals}f}"
    if not negative_zero and text[0] == "-" and not text.strip("-0."):
        text = text[1:]
    return text


# --- lookup tables: digit groups packed little-endian into uint64 (byte 0 = leftmost char) ----
def _pack(strings) -> np.ndarray:
    return np.array(strings, dtype="S8").view("<u8").copy()


@lru_cache(maxsize=None)
def _padded(width: int) -> np.ndarray:
    """``width`` digits with leading zeros: 7 → "0007" (width 4)."""
    return _pack([f"{i:0{width}d}".encode() for i in range(10**width)])


@lru_cache(maxsize=None)
def _lead(width: int, signed: bool, zero_empty: bool) -> np.ndarray:
    """Right-aligned in ``width + signed`` bytes, leading zeros as NUL (removed later); with
    ``signed`` the second half of the table (index + 10**width) carries a '-' before the
    first digit. ``zero_empty``: 0 has no digit (the top group of a longer number)."""
    cells = []
    for negative in ((False, True) if signed else (False,)):
        for i in range(10**width):
            digits = b"" if (zero_empty and i == 0) else str(i).encode()
            text = (b"-" if negative else b"") + digits
            cells.append(text.rjust(width + signed, b"\0"))
    return _pack(cells)


# --- one column of one chunk → pieces ------------------------------------------------------
class _Field:
    """A cell's layout in every row of a chunk: ``width`` bytes, pieces (uint64 (n,) arrays,
    offset from the cell's start, width ≤ 8), constant bytes, and the rows left empty."""

    __slots__ = ("width", "pieces", "constants", "empty_rows")

    def __init__(self):
        self.width = 0
        self.pieces: list[tuple[np.ndarray, int, int]] = []
        self.constants: list[tuple[int, int]] = []  # (offset, byte)
        self.empty_rows = None  # index array of rows whose cell is empty, or None


def _exact_scaled(values: np.ndarray, decimals: int) -> list[int]:
    """round(v·10^d) of each value, signed, by Python's correctly rounded formatting."""
    return [int(f"{v:.{decimals}f}".replace(".", "")) for v in values.tolist()]


def _scale_floats(values: np.ndarray, decimals: int, negative_zero: bool):
    """(scaled int64 ≥ 0, negative bool, empty-row indices or None); None when a value is
    too big for int64 once scaled (the caller falls back to text)."""
    scale = 10.0**decimals
    product = values * scale
    largest = max(float(product.max()), -float(product.min())) if len(product) else 0.0
    empty = None
    if not largest < np.inf:  # NaN or ±inf somewhere (or a product too big for a float)
        finite = np.isfinite(values)
        if not finite.all():
            empty = np.flatnonzero(~finite)
            product[empty] = 0.0
            values = np.where(finite, values, 0.0)
        largest = float(np.abs(product).max())
    rounded = np.rint(product)
    gap = np.subtract(product, rounded)
    np.abs(gap, out=gap)  # distance to the nearest integer; a tie is at 0.5
    big = None
    if largest >= _EXACT_LIMIT:
        if largest >= 2.0**62:  # the float test only pre-filters; the exact value decides
            widest = float(values[np.argmax(np.abs(values))])
            if abs(_exact_scaled(np.array([widest]), decimals)[0]) > _INT64_MAX:
                return None
        big = np.abs(product) >= _EXACT_LIMIT  # rounded by Python below
        rounded[big] = 0.0
        largest = float(np.abs(np.where(big, 0.0, product)).max())
    # chunk-wide tie threshold: a value is trusted when its product is further from x.5 than
    # the largest product's rounding error can move it
    near_tie = gap >= 0.5 - largest * _TIE_MARGIN
    if big is not None:
        near_tie |= big
    scaled = rounded.astype(np.int64)
    if near_tie.any():
        index = np.flatnonzero(near_tie)
        if len(index) > len(values) // 64:
            # the chunk-wide threshold is loose for small values: test each against its own error
            own = gap[index] >= 0.5 - np.abs(product[index]) * _TIE_MARGIN
            if big is not None:
                own |= big[index]
            index = index[own]
        if len(index):
            scaled[index] = _exact_scaled(values[index], decimals)
    if negative_zero:
        negative = np.signbit(values)
        if empty is not None:
            negative[empty] = False
    else:
        negative = scaled < 0  # a value rounding to zero has no sign
    np.abs(scaled, out=scaled)
    return scaled, negative, empty


def _scale_integers(values: np.ndarray, decimals: int):
    if values.dtype == bool:
        values = values.view(np.uint8)
    if len(values) == 0:
        return np.zeros(0, np.int64), np.zeros(0, bool), None
    if values.dtype.kind == "u":
        if int(values.max()) > _INT64_MAX // 10**decimals:
            return None
        return values.astype(np.int64) * 10**decimals, np.zeros(len(values), bool), None
    low, high = int(values.min()), int(values.max())
    if max(-low, high) > _INT64_MAX // 10**decimals:
        return None
    values = values.astype(np.int64)
    return np.abs(values) * 10**decimals, values < 0, None


@lru_cache(maxsize=None)
def _head(int_digits: int, fraction_digits: int, signed: bool) -> np.ndarray:
    """Sign, integer part (no leading zeros), point and the first fraction digits of a number,
    right-aligned in one piece: index ``i`` (+ 10**(int_digits + fraction_digits) when
    negative) → e.g. "-3.14" for i = 314 with (1, 2)."""
    cells = []
    unit = 10**fraction_digits
    for negative in ((False, True) if signed else (False,)):
        for i in range(10 ** (int_digits + fraction_digits)):
            text = str(i // unit) + "." + (f"{i % unit:0{fraction_digits}d}" if fraction_digits else "")
            text = ("-" if negative else "") + text
            cells.append(text.encode().rjust(signed + int_digits + 1 + fraction_digits, b"\0"))
    return _pack(cells)


def _numeric_field(scaled: np.ndarray, negative: np.ndarray, empty, decimals: int) -> _Field:
    field = _Field()
    field.empty_rows = empty
    n = len(scaled)
    top = int(scaled.max()) if n else 0
    digits = len(str(top // 10**decimals))
    signed = bool(negative.any())
    tail_groups, head_fraction = divmod(decimals, 4)
    if decimals and digits + head_fraction <= 4:
        # fast path: one piece for sign + integer + point + first fraction digits, then
        # zero-padded groups of four
        if tail_groups:
            unit = 10 ** (4 * tail_groups)
            head = scaled // unit
            rest = scaled - head * unit
        else:
            head, rest = scaled.copy(), None
        if signed:
            np.add(head, 10 ** (digits + head_fraction), out=head, where=negative)
        width = signed + digits + 1 + head_fraction
        field.pieces.append((_head(digits, head_fraction, signed)[head], 0, width))
        offset = width
        padded = _padded(4)
        for k in range(tail_groups - 1, -1, -1):
            if k:
                group = rest // 10 ** (4 * k)
                rest = rest - group * 10 ** (4 * k)
            else:
                group = rest
            field.pieces.append((padded[group], offset, 4))
            offset += 4
        field.width = offset
        return field
    if decimals:
        unit = 10**decimals
        integer = scaled // unit
        fraction = scaled - integer * unit
    else:
        integer, fraction = scaled, None
    offset = 0
    groups = -(-digits // 4)
    if groups == 1:
        index = integer
        if signed:
            index = integer.copy()
            np.add(index, 10**digits, out=index, where=negative)
        field.pieces.append((_lead(digits, signed, False)[index], 0, digits + signed))
        offset = digits + signed
    else:
        # top group (1–4 digits, no digit when zero, carries the sign), then groups of four:
        # zero-padded below the leading group, zero-suppressed as the leading group, empty above it
        top_digits = digits - 4 * (groups - 1)
        index = integer // 10 ** (4 * (groups - 1))
        if signed:
            np.add(index, 10**top_digits, out=index, where=negative)
        field.pieces.append((_lead(top_digits, signed, True)[index], 0, top_digits + signed))
        offset = top_digits + signed
        for k in range(groups - 2, -1, -1):
            group = (integer // 10 ** (4 * k)) % 10_000
            padded = _padded(4)[group]
            leading = _lead(4, False, k > 0)[group]
            piece = np.where(integer >= 10 ** (4 * (k + 1)), padded, leading)
            field.pieces.append((piece, offset, 4))
            offset += 4
    if decimals:
        field.constants.append((offset, ord(".")))
        offset += 1
        # fraction digits, groups of up to four from the left
        remaining = decimals
        rest = fraction
        while remaining:
            width = min(4, remaining)
            remaining -= width
            if remaining:
                group = rest // 10**remaining
                rest = rest - group * 10**remaining
            else:
                group = rest
            field.pieces.append((_padded(width)[group], offset, width))
            offset += width
    field.width = offset
    return field


def _text_field(cells: np.ndarray) -> _Field:
    """Text cells (S dtype): NUL-padded bytes are already pieces once viewed as uint64."""
    field = _Field()
    n = len(cells)
    size = cells.dtype.itemsize
    if n == 0 or size == 0:
        return field
    raw = np.ascontiguousarray(cells).view(np.uint8).reshape(n, size)
    for forbidden in b",\n\r":
        if (raw == forbidden).any():
            row = int(np.flatnonzero((raw == forbidden).any(axis=1))[0])
            raise ValueError(f"text cell {cells[row]!r} (row {row}) holds {chr(forbidden)!r}: it would break the row")
    words = -(-size // 8)
    padded = np.zeros((n, words * 8), np.uint8)
    padded[:, :size] = raw
    packed = padded.view("<u8")
    for k in range(words):
        field.pieces.append((packed[:, k], 8 * k, min(8, size - 8 * k)))
    field.width = size
    return field


def _python_text(values: np.ndarray, decimals: int, negative_zero: bool) -> np.ndarray:
    if values.dtype.kind in "iub":
        suffix = "." + "0" * decimals if decimals else ""
        return np.array([f"{int(v)}{suffix}".encode() for v in values.tolist()], dtype="S")
    return np.array([python_cell(v, decimals, negative_zero).encode() for v in values.tolist()], dtype="S")


def _field(column: np.ndarray, decimals, negative_zero: bool) -> _Field:
    kind = column.dtype.kind
    if kind in "SU":
        if kind == "U":
            column = np.char.encode(column, "utf-8")
        return _text_field(column)
    if kind not in "biuf":
        raise TypeError(f"column of dtype {column.dtype} cannot be formatted (numbers, bool or text)")
    decimals = int(decimals)
    if not 0 <= decimals <= _MAX_DECIMALS:
        raise ValueError(f"decimals must be 0…{_MAX_DECIMALS}, not {decimals}")
    if kind == "f":
        column = column.astype(np.float64, copy=False)
        scaled = _scale_floats(column, decimals, negative_zero)
    else:
        scaled = _scale_integers(column, decimals)
    if scaled is None:  # beyond int64 once scaled: Python's formatting for this chunk
        return _text_field(_python_text(column, decimals, negative_zero))
    values, negative, empty = scaled
    if empty is not None and len(empty) == len(column):
        return _Field()  # nothing but empty cells
    return _numeric_field(values, negative, empty, decimals)


# --- a chunk of rows ------------------------------------------------------------------------
def _assemble(fields: list[_Field], n: int) -> bytes:
    """Place every field's pieces into fixed-width rows of uint64 words; strip the NUL padding."""
    placed = []  # (array, byte offset in the row, width)
    constants = []
    offset = 0
    for j, field in enumerate(fields):
        for piece, at, width in field.pieces:
            if field.empty_rows is not None:
                piece = piece.copy()
                piece[field.empty_rows] = 0
            placed.append((piece, offset + at, width))
        if field.empty_rows is None:
            constants += [(offset + at, byte) for at, byte in field.constants]
        else:  # a constant ('.') is a piece here: it must vanish from the empty cells
            for at, byte in field.constants:
                piece = np.full(n, byte, np.uint64)
                piece[field.empty_rows] = 0
                placed.append((piece, offset + at, 1))
        offset += field.width
        constants.append((offset, ord(",") if j < len(fields) - 1 else ord("\n")))
        offset += 1
    row_words = -(-offset // 8)
    template = np.zeros(row_words * 8, np.uint8)
    for at, byte in constants:
        template[at] = byte
    template_words = template.view("<u8")
    by_word: list[list[tuple[np.ndarray, int]]] = [[] for _ in range(row_words)]
    for piece, at, width in placed:
        word, shift = divmod(at, 8)
        by_word[word].append((piece, 8 * shift))  # left shift
        if shift + width > 8:
            by_word[word + 1].append((piece, -8 * (8 - shift)))  # right shift: the piece's tail
    rows = np.empty((n, row_words), np.uint64)
    scratch = np.empty(n, np.uint64)
    total = np.empty(n, np.uint64)
    for word, parts in enumerate(by_word):
        constant = np.uint64(template_words[word])
        if not parts:
            rows[:, word] = constant
            continue
        first = True
        for piece, shift in parts:
            if shift > 0:
                np.left_shift(piece, np.uint64(shift), out=scratch)
                source = scratch
            elif shift < 0:
                np.right_shift(piece, np.uint64(-shift), out=scratch)
                source = scratch
            else:
                source = piece
            if first:
                np.copyto(total, source)
                first = False
            else:
                np.bitwise_or(total, source, out=total)
        np.bitwise_or(total, constant, out=rows[:, word])
    return rows.tobytes().translate(None, b"\0")


def format_rows(columns, decimals, negative_zero: bool = False, chunk_rows: int = 32768) -> bytes:
    """CSV text of the rows (see the module docstring); ``b""`` for zero rows.

    columns   list of (N,) arrays: float, int, bool, or bytes/str
    decimals  list of ints (digits after the point), one per column; ``None`` for text
    """
    columns = [np.asarray(c) for c in columns]
    if len(decimals) != len(columns):
        raise ValueError(f"{len(columns)} columns but {len(decimals)} decimals")
    if not columns:
        raise ValueError("no columns")
    n = len(columns[0])
    for j, column in enumerate(columns):
        if column.ndim != 1 or len(column) != n:
            raise ValueError(f"column {j} has shape {column.shape}, expected ({n},)")
    parts = []
    with np.errstate(invalid="ignore", over="ignore"):
        for start in range(0, n, chunk_rows):
            stop = min(n, start + chunk_rows)
            fields = [_field(c[start:stop], d, negative_zero) for c, d in zip(columns, decimals)]
            parts.append(_assemble(fields, stop - start))
    return b"".join(parts)
