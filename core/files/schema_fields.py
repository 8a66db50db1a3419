"""The field specs a schema is built from, and the check that walks a JSON value against one.

:class:`Number`, :class:`Vector`, :class:`Matrix`, :class:`Text`, :class:`Flag`, :class:`ListOf`,
:class:`Record`, :class:`MapOf`, … each check one value and raise :class:`SchemaError` naming the
key (``accelerometer.gain[1]``), the value and what is allowed. The tables of what each file kind
holds are ``imuscope.core.files.schema``'s; this module knows no file kind.

Unknown keys are allowed in a :class:`Record` unless it is ``strict``; ``None`` passes only where
a field is ``optional``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from imuscope.core.errors import LogFormatError


class SchemaError(ValueError):
    """A value does not fit its declared field; ``key`` is where (``gain[1]``), ``problem`` what."""

    def __init__(self, key: str, problem: str):
        self.key, self.problem = key, problem
        super().__init__(f"{key}: {problem}" if key else problem)


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:39] + "…"


def _join(key: str, part) -> str:
    if isinstance(part, int):
        return f"{key}[{part}]"
    return f"{key}.{part}" if key else str(part)


@dataclass(frozen=True)
class Number:
    """A finite number in [minimum, maximum] (None: unbounded that side), of ``unit``; a whole
    number when ``integer``."""

    minimum: float | None = None
    maximum: float | None = None
    unit: str = ""
    integer: bool = False
    optional: bool = False

    def check(self, value, key: str):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            kind = "a whole number" if self.integer else "a number"
            raise SchemaError(
                key, f"{_shown(value)} is not {kind}" + (f" ({self.unit})" if self.unit else "")
            )
        if not math.isfinite(value):
            raise SchemaError(key, f"{value!r} is not a finite number")
        if self.integer and value != int(value):
            raise SchemaError(key, f"{value!r} is not a whole number")
        low = -math.inf if self.minimum is None else self.minimum
        high = math.inf if self.maximum is None else self.maximum
        if not low <= value <= high:
            raise SchemaError(key, f"{value:g}{self._unit()} is outside {self.range_text()}")
        return value

    def _unit(self) -> str:
        return f" {self.unit}" if self.unit else ""

    def range_text(self) -> str:
        if self.minimum is not None and self.maximum is not None:
            return f"{self.minimum:g} … {self.maximum:g}{self._unit()}"
        if self.minimum is not None:
            return f"≥ {self.minimum:g}{self._unit()}"
        return f"≤ {self.maximum:g}{self._unit()}" if self.maximum is not None else "any number"


@dataclass(frozen=True)
class Vector:
    """``length`` numbers, each an ``item``."""

    item: Number
    length: int = 3
    optional: bool = False

    def check(self, value, key: str):
        if not isinstance(value, list) or len(value) != self.length:
            raise SchemaError(key, f"{_shown(value)} is not a list of {self.length} numbers")
        return [self.item.check(v, _join(key, i)) for i, v in enumerate(value)]


@dataclass(frozen=True)
class Matrix:
    """``rows`` lists of ``columns`` numbers, each an ``item``."""

    item: Number
    rows: int = 3
    columns: int = 3
    optional: bool = False

    def check(self, value, key: str):
        if not isinstance(value, list) or len(value) != self.rows:
            raise SchemaError(
                key, f"{_shown(value)} is not {self.rows} rows of {self.columns} numbers"
            )
        return [
            Vector(self.item, self.columns).check(row, _join(key, i)) for i, row in enumerate(value)
        ]


@dataclass(frozen=True)
class Text:
    """Text of at most ``max_chars``, one of ``choices`` when given."""

    max_chars: int = 1000
    choices: tuple = ()
    optional: bool = False

    def check(self, value, key: str):
        if not isinstance(value, str):
            raise SchemaError(key, f"{_shown(value)} is not text")
        if len(value) > self.max_chars:
            raise SchemaError(key, f"{len(value)} characters is longer than {self.max_chars}")
        if self.choices and value not in self.choices:
            raise SchemaError(key, f"{_shown(value)} is not one of {', '.join(self.choices)}")
        return value


@dataclass(frozen=True)
class Flag:
    """true or false."""

    optional: bool = False

    def check(self, value, key: str):
        if not isinstance(value, bool):
            raise SchemaError(key, f"{_shown(value)} is not true or false")
        return value


@dataclass(frozen=True)
class Anything:
    """Any JSON value (checked elsewhere, or not read)."""

    optional: bool = True

    def check(self, value, key: str):
        return value


@dataclass(frozen=True)
class ListOf:
    """A list of at most ``max_items``, each an ``item``."""

    item: object
    max_items: int = 10000
    optional: bool = False

    def check(self, value, key: str):
        if not isinstance(value, list):
            raise SchemaError(key, f"{_shown(value)} is not a list")
        if len(value) > self.max_items:
            raise SchemaError(key, f"{len(value)} entries is more than {self.max_items}")
        return [_check_field(self.item, v, _join(key, i)) for i, v in enumerate(value)]


@dataclass(frozen=True)
class Record:
    """A JSON object with these ``fields`` (name → spec); ``required`` must be present. Unknown
    keys are let through (another version's, a tool's notes) unless ``strict``."""

    fields: dict = field(default_factory=dict)
    required: tuple = ()
    optional: bool = False
    strict: bool = False

    def check(self, value, key: str):
        if not isinstance(value, dict):
            raise SchemaError(key, f"{_shown(value)} is not an object")
        unknown = sorted(set(value) - set(self.fields)) if self.strict else []
        if unknown:
            raise SchemaError(
                key, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted(self.fields))})"
            )
        for name in self.required:
            if name not in value:
                raise SchemaError(_join(key, name), "missing")
        return {
            name: _check_field(self.fields[name], inner, _join(key, name))
            if name in self.fields
            else inner
            for name, inner in value.items()
        }


@dataclass(frozen=True)
class OneOf:
    """One of ``choices`` exactly (numbers or texts; true/false is never 1/0)."""

    choices: tuple
    optional: bool = False

    def check(self, value, key: str):
        if (
            isinstance(value, bool)
            or value not in self.choices
            or type(value) not in {type(c) for c in self.choices}
        ):
            raise SchemaError(
                key, f"{_shown(value)} is not one of {', '.join(map(repr, self.choices))}"
            )
        return value


def _is_column(value) -> bool:
    if isinstance(value, str):
        return 0 < len(value) <= 200
    return isinstance(value, int) and not isinstance(value, bool) and value >= 1


@dataclass(frozen=True)
class Column:
    """A column of a table: its name, or its number from 1 (a file without a header)."""

    optional: bool = False

    def check(self, value, key: str):
        if not _is_column(value):
            raise SchemaError(key, f"{_shown(value)} is not a column name or a number from 1")
        return value


@dataclass(frozen=True)
class Columns:
    """``count`` columns of a table, each a :class:`Column`."""

    count: int
    optional: bool = False

    def check(self, value, key: str):
        if (
            not isinstance(value, list)
            or len(value) != self.count
            or not all(_is_column(v) for v in value)
        ):
            raise SchemaError(
                key, f"{_shown(value)} is not a list of {self.count} column names or numbers from 1"
            )
        return value


@dataclass(frozen=True)
class MapOf:
    """A JSON object whose every value is checked by ``values(name)`` (a spec, or None: an
    unknown name, refused)."""

    values: object
    what: str = "name"
    optional: bool = False

    def check(self, value, key: str):
        if not isinstance(value, dict):
            raise SchemaError(key, f"{_shown(value)} is not an object")
        out = {}
        for name, inner in value.items():
            spec = self.values(name)
            if spec is None:
                raise SchemaError(_join(key, name), f"no such {self.what}")
            out[name] = _check_field(spec, inner, _join(key, name))
        return out


def _check_field(spec, value, key: str):
    if value is None:
        if getattr(spec, "optional", False):
            return None
        raise SchemaError(key, "null where a value is needed")
    return spec.check(value, key)


def check(spec, value, key: str = ""):
    """``value`` when it fits ``spec``; SchemaError naming the key otherwise."""
    return _check_field(spec, value, key)


def check_file(spec, value, path, key: str = ""):
    """:func:`check`, its SchemaError as a LogFormatError naming the file ``path``."""
    try:
        return check(spec, value, key)
    except SchemaError as exc:
        raise LogFormatError(path, str(exc)) from None
