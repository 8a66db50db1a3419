"""A small, strict reader for MATLAB v5 ``.mat`` files: numeric and char matrices only.

Why not ``scipy.io.loadmat``: its compiled reader crashes the process (segmentation fault) on
some corrupted files — found by this project's fuzz tests — and a file from elsewhere must never
take the app down. This reader is pure Python + numpy: every size is checked against the bytes
present before anything is allocated, so bad bytes end in a LogFormatError.

The format (MathWorks, "MAT-File Format", version 5): a 128-byte header (text, subsystem
offset, version, endian indicator ``IM``/``MI``), then data elements, each an 8-byte tag (type,
byte count) or a 4-byte "small element" tag, padded to 8 bytes. ``miCOMPRESSED`` elements hold one
zlib-compressed element. A ``miMATRIX`` holds array flags (class), dimensions, name and the real
(and maybe imaginary) part, stored column-major. Cells, structs, objects and sparse arrays are
skipped (BROAD needs none); complex arrays keep their real part.
"""

from __future__ import annotations

import zlib

import numpy as np

from imuscope.core.errors import LogFormatError

HEADER_BYTES = 128
MAX_VARIABLE_BYTES = 1 << 30  # 1 GiB decompressed per variable: far above any IMU trial

_MI_TYPES = {
    1: "i1",
    2: "u1",
    3: "i2",
    4: "u2",
    5: "i4",
    6: "u4",
    7: "f4",
    9: "f8",
    12: "i8",
    13: "u8",
}
MI_MATRIX, MI_COMPRESSED, MI_UTF8, MI_UTF16, MI_UTF32 = 14, 15, 16, 17, 18
_NUMERIC_CLASSES = {
    6: "f8",
    7: "f4",
    8: "i1",
    9: "u1",
    10: "i2",
    11: "u2",
    12: "i4",
    13: "u4",
    14: "i8",
    15: "u8",
}
MX_CHAR = 4


class _Bad(Exception):
    """Internal: a structural problem, turned into LogFormatError with the file's path."""


def _elements(data: bytes, order: str, start: int = 0):
    """(type, payload bytes) of each data element in ``data`` from ``start``."""
    position, end = start, len(data)
    while position < end:
        if end - position < 8:
            if data[position:].strip(b"\0"):
                raise _Bad(f"{end - position} stray bytes at offset {position}")
            return
        first = int(np.frombuffer(data, order + "u4", 1, position)[0])
        if (
            first >> 16
        ):  # small data element: type and size in one word, payload in the next 4 bytes
            kind, size = first & 0xFFFF, first >> 16
            if size > 4:
                raise _Bad(f"small element of {size} bytes at offset {position}")
            yield kind, data[position + 4 : position + 4 + size]
            position += 8
            continue
        kind = first
        size = int(np.frombuffer(data, order + "u4", 1, position + 4)[0])
        if size > end - position - 8:
            raise _Bad(
                f"element at offset {position} claims {size} bytes, {end - position - 8} remain"
            )
        yield kind, data[position + 8 : position + 8 + size]
        position += 8 + size
        if kind != MI_COMPRESSED:
            position += (-size) % 8  # padding to 8 bytes (compressed elements are not padded)


def _decompress(payload: bytes) -> bytes:
    decoder = zlib.decompressobj()
    try:
        out = decoder.decompress(payload, MAX_VARIABLE_BYTES)
    except zlib.error as exc:
        raise _Bad(f"corrupt compressed element ({exc})") from exc
    if decoder.unconsumed_tail:
        raise _Bad(f"compressed element expands beyond {MAX_VARIABLE_BYTES} bytes")
    return out


def _numbers(kind: int, payload: bytes, order: str) -> np.ndarray:
    code = _MI_TYPES.get(kind)
    if code is None:
        raise _Bad(f"numeric data of unknown type {kind}")
    itemsize = int(code[1])
    if len(payload) % itemsize:
        raise _Bad(f"{len(payload)} bytes of {code} data is not a whole number of values")
    return np.frombuffer(payload, order + code)


def _matrix(payload: bytes, order: str):
    """(name, array or None when skipped) from a miMATRIX payload."""
    parts = list(_elements(payload, order))
    if len(parts) < 3:
        raise _Bad("matrix without flags, dimensions and name")
    (flags_kind, flags), (dims_kind, dims_bytes), (name_kind, name_bytes) = parts[:3]
    if flags_kind != 6 or len(flags) < 4:
        raise _Bad("matrix flags missing")
    matrix_class = int(np.frombuffer(flags, order + "u4", 1)[0]) & 0xFF
    if dims_kind != 5 or not dims_bytes or len(dims_bytes) % 4:
        raise _Bad("matrix dimensions missing")
    dims = [int(d) for d in np.frombuffer(dims_bytes, order + "i4")]
    if any(d < 0 for d in dims):
        raise _Bad(f"negative dimension in {dims}")
    name = name_bytes.decode("ascii", errors="replace")
    count = int(np.prod(dims, dtype=np.float64))
    if matrix_class == MX_CHAR:
        if len(parts) < 4:
            return name, np.array("")
        kind, data = parts[3]
        encoding = {
            MI_UTF8: "utf-8",
            MI_UTF16: "utf-16-le" if order == "<" else "utf-16-be",
            2: "latin-1",
            4: "utf-16-le" if order == "<" else "utf-16-be",
        }.get(kind)
        if encoding is None:
            raise _Bad(f"char data of type {kind}")
        return name, np.array(data.decode(encoding, errors="replace"))
    if matrix_class not in _NUMERIC_CLASSES:
        return name, None  # cell, struct, object, sparse: not needed here
    if len(parts) < 4:
        raise _Bad(f"numeric matrix {name!r} without data")
    values = _numbers(parts[3][0], parts[3][1], order)
    if values.size != count:
        raise _Bad(f"matrix {name!r} has dimensions {dims} but {values.size} values")
    return name, values.astype(float).reshape(dims, order="F")


def read_mat5(path, wanted=None) -> dict:
    """Variables of a MATLAB v5 file as numpy arrays (numeric → float64, char → str array).

    ``wanted``: names to keep (others are skipped without being decoded). Raises LogFormatError.
    """
    try:
        with open(path, "rb") as raw:
            data = raw.read()
    except OSError as exc:
        raise LogFormatError(path, f"cannot open: {exc.strerror or exc}") from exc
    if len(data) < HEADER_BYTES or not data.startswith(b"MATLAB 5.0 MAT-file"):
        raise LogFormatError(path, "not a MATLAB 5.0 MAT-file (header missing)")
    indicator = data[126:128]
    if indicator not in (b"IM", b"MI"):
        raise LogFormatError(
            path, f"MAT-file endian indicator {indicator!r} is neither 'IM' nor 'MI'"
        )
    order = "<" if indicator == b"IM" else ">"
    variables = {"__header__": data[:116].rstrip(b" \0")}
    try:
        for kind, payload in _elements(data, order, HEADER_BYTES):
            if kind == MI_COMPRESSED:
                inner = list(_elements(_decompress(payload), order))
                if len(inner) != 1:
                    raise _Bad("compressed element holds more than one element")
                kind, payload = inner[0]
            if kind != MI_MATRIX:
                continue  # anything else at top level carries no variable
            if wanted is not None:
                name = _peek_name(payload, order)
                if name not in wanted:
                    continue
            name, value = _matrix(payload, order)
            if value is not None:
                variables[name] = value
    except _Bad as exc:
        raise LogFormatError(path, f"corrupt MAT-file: {exc}") from None
    return variables


def _peek_name(payload: bytes, order: str) -> str | None:
    for index, (kind, data) in enumerate(_elements(payload, order)):
        if index == 2:
            return data.decode("ascii", errors="replace")
    return None


_CLASS_NAMES = {
    1: "cell",
    2: "struct",
    3: "object",
    4: "char",
    5: "sparse",
    6: "double",
    7: "single",
    8: "int8",
    9: "uint8",
    10: "int16",
    11: "uint16",
    12: "int32",
    13: "uint32",
    14: "int64",
    15: "uint64",
}


def list_mat5(path) -> list[tuple[str, tuple, str]]:
    """(name, dimensions, MATLAB class) of every top-level variable, without decoding any data:
    what a refusal shows of a file that is not the expected one. Raises LogFormatError."""
    try:
        with open(path, "rb") as raw:
            data = raw.read()
    except OSError as exc:
        raise LogFormatError(path, f"cannot open: {exc.strerror or exc}") from exc
    if len(data) < HEADER_BYTES or data[126:128] not in (b"IM", b"MI"):
        raise LogFormatError(path, "not a MATLAB 5.0 MAT-file (header missing)")
    order = "<" if data[126:128] == b"IM" else ">"
    found = []
    try:
        for kind, payload in _elements(data, order, HEADER_BYTES):
            if kind == MI_COMPRESSED:
                inner = list(_elements(_decompress(payload), order))
                if len(inner) != 1:
                    continue
                kind, payload = inner[0]
            if kind != MI_MATRIX:
                continue
            parts = []
            for index, part in enumerate(_elements(payload, order)):
                parts.append(part)
                if index == 2:
                    break
            if len(parts) < 3 or len(parts[0][1]) < 4 or len(parts[1][1]) % 4:
                continue
            matrix_class = int(np.frombuffer(parts[0][1], order + "u4", 1)[0]) & 0xFF
            dims = tuple(int(d) for d in np.frombuffer(parts[1][1], order + "i4"))
            found.append(
                (
                    parts[2][1].decode("ascii", errors="replace"),
                    dims,
                    _CLASS_NAMES.get(matrix_class, "?"),
                )
            )
    except _Bad as exc:
        raise LogFormatError(path, f"corrupt MAT-file: {exc}") from None
    return found
