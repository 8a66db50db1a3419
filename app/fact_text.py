"""A fact (a profile's, a device's, a log's) as one line for people: numbers to 6 significant
digits, lists (a matrix too) bracketed, nothing as "–". What Device → Information…, Device →
Profile… and ``imuscope profile`` show; their JSON keeps every digit."""

from __future__ import annotations

import json


def one_line(value) -> str:
    if value is None:
        return "–"
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return json.dumps(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(one_line(v) for v in value) + "]"
    return json.dumps(value, default=str)
