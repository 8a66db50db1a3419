"""Strict JSON for everything imuscope reads from disk (profiles, calibrations, headers, settings).

Plain ``json.loads`` accepts ``NaN``/``Infinity`` and silently keeps the last of duplicated keys;
a calibration file with either is damaged, not valid. Errors come back as LogFormatError naming
the file, the line and the problem. No code ever runs from data: JSON only, never pickle/eval.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from core.errors import LogFormatError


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


def loads_strict(text: str, source="<text>", line_offset: int = 0):
    """Parse JSON text strictly; ``source`` and ``line_offset`` place errors in their file."""
    try:
        return json.loads(text, parse_constant=_refuse_constant, object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as exc:
        raise LogFormatError(source, f"invalid JSON: {exc.msg} (column {exc.colno})", line=line_offset + exc.lineno) from exc
    except (ValueError, RecursionError) as exc:
        raise LogFormatError(source, f"invalid JSON: {exc}", line=line_offset + 1 if line_offset else None) from exc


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
    """Read and strictly parse a JSON file no larger than ``max_bytes``."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise LogFormatError(path, f"{size} bytes is too large for a JSON file (limit {max_bytes})")
        raw = path.read_bytes()
    except OSError as exc:
        raise LogFormatError(path, exc.strerror or str(exc)) from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise LogFormatError(path, f"not UTF-8 text (byte {exc.start})") from exc
    return loads_strict(text, path)


def dumps(value, **kwargs) -> str:
    """JSON text that :func:`loads_strict` reads back (NaN/inf refused at write time too)."""
    return json.dumps(value, allow_nan=False, **kwargs)
