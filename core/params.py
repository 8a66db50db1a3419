"""Engine parameters a user may set: declared per engine, parsed from text, checked, written back.

Every engine class lists its tunable parameters in ``parameters`` (a tuple of :class:`Parameter`:
name, default, unit, range, one line of help). An *engine spec* names an engine with some of them
set, the form ``--engine`` and ``--engines`` take on the command line and the window passes to its
jobs::

    vqf:tauMag=15,tauAcc=2        fusion:gain=0.3        tuned        seed:window_samples=20

:func:`parse_engine_spec` turns a spec into (name, typed values) and refuses an unknown name, a
value of the wrong kind or outside its range, with a message that says which and what is allowed;
:func:`engine_spec` writes the canonical spec back (declaration order, defaults left out), so two
specs that run the same engine read the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SPEC_SEPARATOR = ":"
_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


@dataclass(frozen=True)
class Parameter:
    """One tunable parameter. ``default`` fixes its kind (bool, int or float); ``unit`` is how
    its value reads ("s", "°/s", "" for a plain number); ``minimum``/``maximum`` bound it
    (inclusive; None: unbounded on that side)."""

    name: str
    default: float | int | bool
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None

    @property
    def kind(self) -> type:
        return type(self.default)

    def with_default(self, default) -> "Parameter":
        """The same parameter with another default (an engine that retunes one of its base's)."""
        return Parameter(
            self.name, self.kind(default), self.unit, self.description, self.minimum, self.maximum
        )

    def parse(self, text: str):
        """The value ``text`` spells, of this parameter's kind and in its range; ValueError says why not."""
        text = str(text).strip()
        if self.kind is bool:
            if text.lower() in _TRUE:
                return True
            if text.lower() in _FALSE:
                return False
            raise ValueError(f"{self.name} is on or off (true/false, 1/0), not {text!r}")
        try:
            value = int(text) if self.kind is int else float(text)
        except ValueError:
            kind = "a whole number" if self.kind is int else "a number"
            raise ValueError(f"{self.name} is {kind}, not {text!r}") from None
        return self.check(value)

    def check(self, value):
        """``value`` as this parameter's kind, if it is within range; ValueError otherwise."""
        if self.kind is bool:
            if not isinstance(value, (bool, int)) or value not in (0, 1):
                raise ValueError(f"{self.name} is on or off, not {value!r}")
            return bool(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{self.name} is a number, not {value!r}")
        if self.kind is int and float(value) != int(value):
            raise ValueError(f"{self.name} is a whole number, not {value!r}")
        value = self.kind(value)
        if not math.isfinite(value):
            raise ValueError(f"{self.name} must be a finite number, not {value!r}")
        low = -math.inf if self.minimum is None else self.minimum
        high = math.inf if self.maximum is None else self.maximum
        if not low <= value <= high:
            raise ValueError(f"{self.name} = {value:g} is outside its range {self.range_text()}")
        return value

    def range_text(self) -> str:
        """ "0.1 … 120 s", "≥ 0 °/s", "on/off"."""
        if self.kind is bool:
            return "on/off"
        unit = f" {self.unit}" if self.unit else ""
        if self.minimum is not None and self.maximum is not None:
            return f"{self.minimum:g} … {self.maximum:g}{unit}"
        if self.minimum is not None:
            return f"≥ {self.minimum:g}{unit}"
        if self.maximum is not None:
            return f"≤ {self.maximum:g}{unit}"
        return "any" + unit

    def value_text(self, value) -> str:
        """A value as it reads in a spec: "15", "0.3", "false"."""
        if self.kind is bool:
            return "true" if value else "false"
        return (
            f"{value:.12g}" if self.kind is float else str(int(value))
        )  # 12 digits: a spec reads back the same


def split_spec(spec: str) -> tuple[str, str]:
    """("vqf", "tauMag=15") from "vqf:tauMag=15"; ("vqf", "") from "vqf"."""
    name, _, settings = str(spec).partition(SPEC_SEPARATOR)
    return name.strip(), settings.strip()


def spec_name(spec: str | None) -> str | None:
    """The engine name of a spec ("vqf" of "vqf:tauMag=15"); None stays None."""
    return None if spec is None else split_spec(spec)[0]


def parse_settings(parameters, settings: str, owner: str) -> dict:
    """``"tauMag=15,tauAcc=2"`` → {"tauMag": 15.0, "tauAcc": 2.0}, checked against ``parameters``;
    ``owner`` names whose they are in a message ("engine 'vqf'", "the foot detector")."""
    by_name = {p.name: p for p in parameters}
    values: dict = {}
    for item in filter(None, (part.strip() for part in settings.split(","))):
        key, equals, text = item.partition("=")
        key = key.strip()
        if not equals or not key:
            raise ValueError(f"{owner}: {item!r} is not NAME=VALUE")
        if key not in by_name:
            valid = ", ".join(by_name) if by_name else "none"
            raise ValueError(f"{owner} has no parameter {key!r}; its parameters: {valid}")
        if key in values:
            raise ValueError(f"{owner}: {key} is set twice")
        try:
            values[key] = by_name[key].parse(text)
        except ValueError as exc:
            raise ValueError(f"{owner}: {exc}") from None
    return values


def usable_values(parameters, values: dict) -> dict:
    """The entries of ``values`` that name a parameter and fit it, typed; the others left out
    (settings written by another version, or edited by hand)."""
    by_name = {p.name: p for p in parameters}
    usable = {}
    for key, value in values.items():
        try:
            usable[key] = by_name[key].check(value)
        except (KeyError, ValueError):
            continue
    return usable


def changed_values(parameters, values: dict) -> dict:
    """The values that differ from their defaults, in declaration order."""
    return {
        p.name: values[p.name]
        for p in parameters
        if p.name in values and values[p.name] != p.default
    }


def spec_text(name: str, parameters, values: dict) -> str:
    """The canonical spec: ``name``, then the values that differ from the defaults ("vqf:tauMag=15")."""
    settings = settings_text(parameters, values)
    return f"{name}{SPEC_SEPARATOR}{settings}" if settings else name


def settings_text(parameters, values: dict) -> str:
    """ "tauMag=15,tauAcc=2": the values that differ from the defaults, in declaration order."""
    changed = changed_values(parameters, values)
    by_name = {p.name: p for p in parameters}
    return ",".join(f"{key}={by_name[key].value_text(value)}" for key, value in changed.items())


def sweep_combinations(values: dict, sweeps) -> list[dict]:
    """Every combination of the ``sweeps`` ("tauMag=5,10,20" each: a name and the values it
    takes, as text) over ``values``, a sweep's value replacing the one in ``values``; ValueError
    for a sweep that is not NAME=VALUE[,VALUE…]. The values are checked where they are used."""
    combinations = [dict(values)]
    for sweep in sweeps:
        key, equals, texts = str(sweep).partition("=")
        texts = [text.strip() for text in texts.split(",") if text.strip()]
        if not equals or not key.strip() or not texts:
            raise ValueError(f"sweep {sweep!r} is not NAME=VALUE[,VALUE…]")
        combinations = [{**combo, key.strip(): text} for combo in combinations for text in texts]
    return combinations


def settings_of(values: dict) -> str:
    """``{"tauMag": "5", "tauAcc": 2.0}`` → "tauMag=5,tauAcc=2.0", for a spec to parse."""
    return ",".join(f"{key}={value}" for key, value in values.items())
