"""Strict JSON for everything imuscope reads from disk (profiles, calibrations, headers, settings).

Plain ``json.loads`` accepts ``NaN``/``Infinity`` and silently keeps the last of duplicated keys;
a calibration file with either is damaged, not valid. Errors come back as LogFormatError naming
the file, the line and the problem. No code ever runs from data: JSON only, never pickle/eval.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from imuscope.core.errors import LogFormatError


def json_safe(value):
    """A JSON-able copy for writing: NaN and ±inf become null (strict JSON has neither, and a
    figure without a value is unknown, not a number), numpy arrays and scalars Python values,
    tuples lists and keys text."""
    import numpy as np

    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def _no_duplicate_keys(pairs):
    result = {}
    for key, value in pairs:
        if key in result:
            raise ValueError(f"key {key!r} appears twice")
        result[key] = value
    return result


MAX_INTEGER_DIGITS = 18
"""Longer integers are refused: no count, serial or setting imuscope reads needs more, a float
cannot hold them exactly, and a 4,000-digit one would end in an OverflowError at first use."""


class _OutOfRange:
    """A number the text holds that no float or sane integer can: kept with its text until the
    walk that names its key (json's hooks are not told the key)."""

    __slots__ = ("text", "why")

    def __init__(self, text: str, why: str):
        self.text, self.why = text, why

    def shown(self) -> str:
        number = (
            self.text if len(self.text) <= 24 else f"a {len(self.text.lstrip('-'))}-digit number"
        )
        return f"{number} is {self.why}"


def _parse_float(text: str):
    value = float(text)
    return (
        value if math.isfinite(value) else _OutOfRange(text, "beyond a float's range")
    )  # 1e999: infinity


def _parse_int(text: str):
    if len(text.lstrip("-")) <= MAX_INTEGER_DIGITS:
        return int(text)
    return _OutOfRange(text, f"an integer of more than {MAX_INTEGER_DIGITS} digits")


def _key_path(path: tuple) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "the value"


def _find_out_of_range(value, path=()):
    """(key path, the number's text) of the first out-of-range number in ``value``, or None."""
    if isinstance(value, _OutOfRange):
        return _key_path(path), value.shown()
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list):
        items = enumerate(value)
    else:
        return None
    for key, inner in items:
        found = _find_out_of_range(inner, (*path, key))
        if found:
            return found
    return None


def loads_strict(
    text: str, source="<text>", line_offset: int = 0, refuse_out_of_range: bool = True
):
    """Parse JSON text strictly; ``source`` and ``line_offset`` place errors in their file.

    Refused, with the key named: NaN/Infinity, a repeated key, a number beyond a float's range
    (``1e999`` would read as infinity) and an integer of more than MAX_INTEGER_DIGITS digits.
    ``refuse_out_of_range=False`` lets the last two through (as ±inf and int) for a caller that
    checks every field itself and names its own reasons (a UDP datagram's validator)."""
    numbers = {"parse_float": _parse_float, "parse_int": _parse_int} if refuse_out_of_range else {}
    try:
        value = json.loads(
            text, parse_constant=_refuse_constant, object_pairs_hook=_no_duplicate_keys, **numbers
        )
    except json.JSONDecodeError as exc:
        raise LogFormatError(
            source, f"invalid JSON: {exc.msg} (column {exc.colno})", line=line_offset + exc.lineno
        ) from exc
    except (ValueError, RecursionError, OverflowError) as exc:
        raise LogFormatError(
            source, f"invalid JSON: {exc}", line=line_offset + 1 if line_offset else None
        ) from exc
    found = _find_out_of_range(value) if refuse_out_of_range else None
    if found:
        key, number = found
        raise LogFormatError(
            source, f"{key}: {number}: refused", line=line_offset + 1 if line_offset else None
        )
    return value


def json_object(value) -> dict:
    """A header or profile value as a dict: a dict as it is, JSON text of an object parsed
    strictly; anything else (None, a number, bad or non-object JSON) → {}."""
    if isinstance(value, str):
        try:
            value = loads_strict(value)
        except LogFormatError:
            return {}
    return dict(value) if isinstance(value, dict) else {}


def load_json_file(path, max_bytes: int = 16 * 1024 * 1024):
    """Read and strictly parse a JSON file no larger than ``max_bytes``: a regular file only (a
    FIFO, ``/dev/zero``: refused, see imuscope.core.files.inputs), the cap counted in bytes read."""
    from imuscope.core.files.inputs import read_capped

    path = Path(path)
    raw = read_capped(path, max_bytes, "JSON file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise LogFormatError(path, f"not UTF-8 text (byte {exc.start})") from exc
    return loads_strict(text, path)


def dumps(value, **kwargs) -> str:
    """JSON text that :func:`loads_strict` reads back (NaN/inf refused at write time too)."""
    return json.dumps(value, allow_nan=False, **kwargs)
