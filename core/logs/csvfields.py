"""Fixed-width CSV text fields by vectorised integer arithmetic, and their assembly into rows:
the numpy path of :mod:`imuscope.core.logs.csvformat` (whose docstring says how and why it is exact and fast).

Each column of a chunk becomes a :class:`_Field` of uint64 "pieces" at fixed byte offsets
(:func:`_field`); :func:`_assemble` ORs them into fixed-width rows and drops the NUL padding.
:func:`python_cell` is the per-cell reference both paths match.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

_TIE_MARGIN = 2.0**-51  # relative: 4× the rounding error of one float multiplication
_EXACT_LIMIT = 2.0**52  # above this |v|·10^d the float product has no fractional bits left
_INT64_MAX = np.iinfo(np.int64).max


def python_cell(value: float, decimals: int, negative_zero: bool = False) -> str:
    """One cell the slow way (the reference this module matches): ``f"{value:.{decimals}f}"``,
    NaN/inf → "", and no sign on a value that rounds to zero unless ``negative_zero``."""
    if value - value != 0.0:  # NaN or ±inf
        return ""
    text = f"{value:.{decimals}f}"
    if not negative_zero and text[0] == "-" and not text.strip("-0."):
        text = text[1:]
    return text


# --- lookup tables: digit groups packed little-endian into uint64 (byte 0 = leftmost char) ----
def _render(
    count: int, int_digits: int, fraction_digits: int, point: bool, signed: bool, zero_empty: bool
) -> np.ndarray:
    """Table of ``count`` (×2 when ``signed``: the second half negative) numbers ``i`` written as
    sign, integer part ``i // 10**fraction_digits`` without leading zeros, optional point and
    ``fraction_digits`` zero-padded digits, right-aligned in ``signed + int_digits + point +
    fraction_digits`` bytes with NUL on the left; ``zero_empty``: an integer part 0 has no digit."""
    width = signed + int_digits + point + fraction_digits
    assert width <= 8
    i = np.arange(count, dtype=np.int64)
    integer, fraction = np.divmod(i, 10**fraction_digits)
    chars = np.zeros((count, 8), np.uint8)
    column = width - 1
    for p in range(fraction_digits):
        chars[:, column - p] = 48 + (fraction // 10**p) % 10
    column -= fraction_digits
    if point:
        chars[:, column] = ord(".")
        column -= 1
    shown = np.ones(count, np.int64)  # digits of the integer part
    for p in range(1, int_digits):
        shown += integer >= 10**p
    if zero_empty:
        shown[integer == 0] = 0
    for p in range(int_digits):
        chars[:, column - p] = np.where(p < shown, 48 + (integer // 10**p) % 10, 0)
    if signed:
        negative = chars.copy()
        negative[np.arange(count), column - shown] = ord("-")
        chars = np.concatenate([chars, negative])
    table = chars.view("<u8").ravel()
    table.flags.writeable = False  # shared by every call (lru_cache)
    return table


@lru_cache(maxsize=None)
def _padded(width: int) -> np.ndarray:
    """``width`` digits with leading zeros: 7 → "0007" (width 4)."""
    return _render(10**width, 0, width, False, False, False)


@lru_cache(maxsize=None)
def _lead(width: int, signed: bool, zero_empty: bool) -> np.ndarray:
    """Right-aligned in ``width + signed`` bytes, leading zeros as NUL (removed later); with
    ``signed`` the second half of the table (index + 10**width) carries a '-' before the
    first digit. ``zero_empty``: 0 has no digit (the top group of a longer number)."""
    return _render(10**width, width, 0, False, signed, zero_empty)


@lru_cache(maxsize=None)
def _head(int_digits: int, fraction_digits: int, signed: bool) -> np.ndarray:
    """Sign, integer part (no leading zeros), point and the first fraction digits of a number,
    right-aligned in one piece: index ``i`` (+ 10**(int_digits + fraction_digits) when
    negative) → e.g. "-3.14" for i = 314 with (1, 2)."""
    return _render(
        10 ** (int_digits + fraction_digits), int_digits, fraction_digits, True, signed, False
    )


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


_DTYPES = {t: np.dtype(t) for t in (np.float64, np.int64, np.uint64, bool)}


class _Pool:
    """Work arrays of one chunk length, handed out and taken back in bulk: a chunk's dozens of
    temporaries would otherwise be fresh 100 kB+ allocations each time, which the C allocator
    returns to the OS and page-faults back in (measured: ~15 % of the time)."""

    __slots__ = ("length", "text", "_free", "_used")

    def __init__(self, length: int):
        self.length = length
        self.text = bytearray()  # the chunk's fixed-width rows (see _assemble)
        self._free: dict = {}
        self._used: list = []

    def get(self, dtype, n: int) -> np.ndarray:
        key = _DTYPES.get(dtype) or np.dtype(dtype)
        stack = self._free.get(key)
        array = stack.pop() if stack else np.empty(self.length, key)
        self._used.append((key, array))
        return array[:n]

    def release(self) -> None:
        for key, array in self._used:
            self._free.setdefault(key, []).append(array)
        self._used.clear()


def _exact_scaled(values: np.ndarray, decimals: int) -> list[int]:
    """round(v·10^d) of each value, signed, by Python's correctly rounded formatting."""
    return [int(f"{v:.{decimals}f}".replace(".", "")) for v in values.tolist()]


def _scale_floats(values: np.ndarray, decimals: int, negative_zero: bool, work: _Pool):
    """(scaled int64 ≥ 0, negative bool, empty-row indices or None); None when a value is
    too big for int64 once scaled (the caller falls back to text)."""
    n = len(values)
    scale = 10.0**decimals
    product = np.multiply(values, scale, out=work.get(np.float64, n))
    largest = max(float(product.max()), -float(product.min())) if n else 0.0
    empty = None
    if not largest < np.inf:  # NaN or ±inf somewhere (or a product too big for a float)
        finite = np.isfinite(values)
        if not finite.all():
            empty = np.flatnonzero(~finite)
            product[empty] = 0.0
            values = np.where(finite, values, 0.0)
        largest = float(np.abs(product).max())
    rounded = np.rint(product, out=work.get(np.float64, n))
    gap = np.subtract(product, rounded, out=work.get(np.float64, n))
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
    # Which values Python must round: rounding is monotonic and x.5 is a float here (< 2^52),
    # so a product p = fl(|v|·10^d) can reach a tie but never cross it — ``gap >= 0.5`` alone
    # would catch every doubtful value. The margin (a few ulps of the chunk's largest product)
    # is belt and braces, at the price of a few more values rounded the slow way.
    near_tie = np.greater_equal(gap, 0.5 - largest * _TIE_MARGIN, out=work.get(bool, n))
    if big is not None:
        near_tie |= big
    scaled = work.get(np.int64, n)
    scaled[...] = rounded
    if near_tie.any():
        index = np.flatnonzero(near_tie)
        if len(index) > n // 64:
            # the chunk-wide threshold is loose for small values: test each against its own error
            own = gap[index] >= 0.5 - np.abs(product[index]) * _TIE_MARGIN
            if big is not None:
                own |= big[index]
            index = index[own]
        if len(index):
            scaled[index] = _exact_scaled(values[index], decimals)
    if negative_zero:
        negative = np.signbit(values, out=work.get(bool, n))
        if empty is not None:
            negative[empty] = False
    else:
        negative = np.less(scaled, 0, out=work.get(bool, n))  # a value rounding to zero has no sign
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


def _lookup(table: np.ndarray, index: np.ndarray, pieces: _Pool) -> np.ndarray:
    # mode="clip": with the default "raise", take() buffers its output (indices are in range)
    return np.take(table, index, out=pieces.get(np.uint64, len(index)), mode="clip")


def _numeric_field(
    scaled: np.ndarray, negative: np.ndarray, empty, decimals: int, work: _Pool, pieces: _Pool
) -> _Field:
    """Pieces of a number cell; ``work`` holds temporaries, ``pieces`` what lives until assembly."""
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
            head = np.floor_divide(scaled, unit, out=work.get(np.int64, n))
            rest = np.multiply(head, unit, out=work.get(np.int64, n))
            np.subtract(scaled, rest, out=rest)
        else:
            head, rest = scaled, None
        if signed:
            np.add(head, 10 ** (digits + head_fraction), out=head, where=negative)
        width = signed + digits + 1 + head_fraction
        field.pieces.append((_lookup(_head(digits, head_fraction, signed), head, pieces), 0, width))
        offset = width
        padded = _padded(4)
        for k in range(tail_groups - 1, -1, -1):
            if k:
                group = np.floor_divide(rest, 10 ** (4 * k), out=work.get(np.int64, n))
                lower = np.multiply(group, 10 ** (4 * k), out=work.get(np.int64, n))
                rest = np.subtract(rest, lower, out=lower)
            else:
                group = rest
            field.pieces.append((_lookup(padded, group, pieces), offset, 4))
            offset += 4
        field.width = offset
        return field
    if decimals:
        unit = 10**decimals
        integer = np.floor_divide(scaled, unit, out=work.get(np.int64, n))
        fraction = np.multiply(integer, unit, out=work.get(np.int64, n))
        np.subtract(scaled, fraction, out=fraction)
    else:
        integer, fraction = scaled, None
    offset = 0
    groups = -(-digits // 4)
    if groups == 1:
        index = integer
        if signed:
            index = work.get(np.int64, n)
            np.copyto(index, integer)
            np.add(index, 10**digits, out=index, where=negative)
        field.pieces.append(
            (_lookup(_lead(digits, signed, False), index, pieces), 0, digits + signed)
        )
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
                group = np.floor_divide(rest, 10**remaining, out=work.get(np.int64, n))
                lower = np.multiply(group, 10**remaining, out=work.get(np.int64, n))
                rest = np.subtract(rest, lower, out=lower)
            else:
                group = rest
            field.pieces.append((_lookup(_padded(width), group, pieces), offset, width))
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
            raise ValueError(
                f"text cell {cells[row]!r} (row {row}) holds {chr(forbidden)!r}: it would break the row"
            )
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
    return np.array(
        [python_cell(v, decimals, negative_zero).encode() for v in values.tolist()], dtype="S"
    )


def _field(column: np.ndarray, decimals, negative_zero: bool, work: _Pool, pieces: _Pool) -> _Field:
    kind = column.dtype.kind
    if kind in "SU":
        if kind == "U":
            column = np.char.encode(column, "utf-8")
        return _text_field(column)
    decimals = int(decimals)
    if kind == "b" and decimals == 0:  # 0/1: the digit is the value plus ord("0")
        field = _Field()
        piece = pieces.get(np.uint64, len(column))
        np.add(column.view(np.uint8), ord("0"), out=piece, casting="unsafe")
        field.pieces.append((piece, 0, 1))
        field.width = 1
        return field
    if kind == "f":
        column = column.astype(np.float64, copy=False)
        scaled = _scale_floats(column, decimals, negative_zero, work)
    else:
        scaled = _scale_integers(column, decimals)
    if scaled is None:  # beyond int64 once scaled: Python's formatting for this chunk
        return _text_field(_python_text(column, decimals, negative_zero))
    values, negative, empty = scaled
    if empty is not None and len(empty) == len(column):
        return _Field()  # nothing but empty cells
    field = _numeric_field(values, negative, empty, decimals, work, pieces)
    work.release()
    return field


# --- a chunk of rows ------------------------------------------------------------------------
def _assemble(fields: list[_Field], n: int, work: _Pool) -> bytearray:
    """Place every field's pieces into fixed-width rows of uint64 words; strip the NUL padding."""
    placed = []  # (array, byte offset in the row, width)
    constants = []
    offset = 0
    for j, field in enumerate(fields):
        for piece, at, width in field.pieces:
            if field.empty_rows is not None:
                piece[field.empty_rows] = 0  # the piece is ours (a lookup's output)
            placed.append((piece, offset + at, width))
        if field.empty_rows is None:
            constants += [(offset + at, byte) for at, byte in field.constants]
        else:  # a constant ('.') is a piece here: it must vanish from the empty cells
            for at, byte in field.constants:
                piece = work.get(np.uint64, n)
                piece.fill(byte)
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
    # the rows live in a bytearray that the chunks reuse: translate() reads it without a copy
    size = n * row_words * 8
    buffer = work.text
    if len(buffer) > size:
        del buffer[size:]
    elif len(buffer) < size:
        buffer.extend(bytes(size - len(buffer)))
    rows = np.frombuffer(buffer, np.uint64).reshape(n, row_words)
    scratch = work.get(np.uint64, n)
    total = work.get(np.uint64, n)
    for word, parts in enumerate(by_word):
        constant = np.uint64(template_words[word])
        target = rows[:, word]
        if not parts:
            target[...] = constant
            continue
        accumulated = None
        for k, (piece, shift) in enumerate(parts):
            if shift > 0:
                source = np.left_shift(piece, np.uint64(shift), out=scratch)
            elif shift < 0:
                source = np.right_shift(piece, np.uint64(-shift), out=scratch)
            else:
                source = piece
            out = target if k == len(parts) - 1 else total
            if accumulated is None:  # the constant bytes come in with the first piece
                accumulated = np.bitwise_or(source, constant, out=out)
            else:
                accumulated = np.bitwise_or(accumulated, source, out=out)
    del rows, target  # no numpy view may hold the buffer when the next chunk resizes it
    return buffer.translate(None, b"\0")
