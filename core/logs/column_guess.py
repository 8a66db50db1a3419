"""First guesses for a column map of an unknown CSV: its layout, then which column is what.

The window's import dialog (``imuscope.app.gui.import_dialog``) starts from these and the user corrects
them; nothing here is used to read a file without the user seeing it. The layout (delimiter,
comment prefix, header rows) is told from the first lines; the columns from their names
(``gyro_x``, ``GX``, ``Gyroscope X (deg/s)``, ``qw`` …); the units from a unit in the name or a
units row, else from what the values do (an accelerometer's norm near 9.8 is m/s², near 1 g; a
compass near 50 µT; a time column's step). The time unit is the one that makes the median step
most like an IMU's (10 ms on a log scale).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from imuscope.core.logs.tables import sniff_delimiter, split_header

DELIMITERS = (",", ";", "\t", " ")
COMMENT_PREFIXES = ("//", "#", "%", ";")
SENSORS = ("gyro", "acc", "mag")
UNITS = {"gyro": ("rad/s", "deg/s"), "acc": ("m/s2", "g"), "mag": ("uT", "gauss", "mG", "nT")}
TIME_UNITS = ("s", "ms", "us", "ns")
_TIME_FACTORS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
_NUMBER = re.compile(r"^[+-]?(\d+[.,]?\d*|[.,]\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.IGNORECASE)

# a column name's stem (lower case, letters and digits only, the axis letter taken off) → what it is
_STEMS = (
    (
        "gyro",
        ("gyroscope", "gyro", "gyr", "angularvelocity", "angvel", "omega", "rate", "gy", "w", "g"),
    ),
    ("acc", ("accelerometer", "acceleration", "accel", "acc", "a")),
    ("mag", ("magnetometer", "magneticfield", "magnetic", "compass", "mag", "m", "b")),
)
_UNIT_WORDS = {
    "deg/s": "deg/s",
    "dps": "deg/s",
    "°/s": "deg/s",
    "degs": "deg/s",
    "rad/s": "rad/s",
    "rads": "rad/s",
    "m/s2": "m/s2",
    "m/s^2": "m/s2",
    "m/s²": "m/s2",
    "ms2": "m/s2",
    "g": "g",
    "ut": "uT",
    "µt": "uT",
    "μt": "uT",
    "nt": "nT",
    "gauss": "gauss",
    "mg": "mG",
    "s": "s",
    "sec": "s",
    "ms": "ms",
    "us": "us",
    "µs": "us",
    "ns": "ns",
    "m": "m",
    "mm": "mm",
}


@dataclass
class Layout:
    """How the text is laid out: ``delimiter``; ``header_rows`` (0: none, else the first names
    the columns); ``comment``: the prefix of lines skipped before the header (None: none)."""

    delimiter: str = ","
    header_rows: int = 1
    comment: str | None = None


@dataclass
class Lines:
    """The text split as a layout says: ``names`` (one a column; "1", "2"… with no header),
    ``header`` and ``data``: (line number from 1, cells) of the header rows and the data rows."""

    names: list
    header: list = field(default_factory=list)
    data: list = field(default_factory=list)

    def values(self) -> np.ndarray:
        """The data rows as floats (NaN where a cell is empty or not a number), (rows, columns)."""
        out = np.full((len(self.data), len(self.names)), np.nan)
        for i, (_, cells) in enumerate(self.data):
            for j, cell in enumerate(cells[: len(self.names)]):
                cell = cell.strip().strip('"')
                if _NUMBER.match(cell):
                    out[i, j] = float(cell.replace(",", "."))
        return out


def _is_numeric_row(cells) -> bool:
    filled = [c.strip().strip('"') for c in cells if c.strip().strip('"')]
    return bool(filled) and all(_NUMBER.match(c) for c in filled)


def _cells(line: str, delimiter: str) -> list[str]:
    if delimiter == " ":
        return line.split()
    return line.rstrip("\r\n").split(delimiter)


def guess_layout(text: str) -> Layout:
    """The delimiter, comment prefix and header rows the first lines of ``text`` suggest."""
    lines = [line for line in text.lstrip("\ufeff").splitlines()[:400] if line.strip()]
    comment = None
    for prefix in COMMENT_PREFIXES:
        leading = 0
        while leading < len(lines) and lines[leading].startswith(prefix):
            leading += 1
        if 0 < leading < len(lines) and not any(
            line.startswith(prefix) for line in lines[leading + 1 : leading + 20]
        ):
            comment = prefix
            break
    body = [line for line in lines if not (comment and line.startswith(comment))]
    if not body:
        return Layout(comment=comment)
    delimiter = sniff_delimiter(body[0])
    if body[0].count(delimiter) == 0 and len(body[0].split()) > 1:
        delimiter = " "
    header_rows = 0
    while header_rows < min(len(body), 20) and not _is_numeric_row(
        _cells(body[header_rows], delimiter)
    ):
        header_rows += 1
    return Layout(delimiter, header_rows, comment)


def split_lines(text: str, layout: Layout, max_rows: int = 200) -> Lines:
    """The first ``max_rows`` data rows of ``text`` and its header, as ``layout`` says."""
    numbered = list(enumerate(text.lstrip("\ufeff").splitlines(), start=1))
    start = 0
    if layout.comment:
        while start < len(numbered) and (
            numbered[start][1].startswith(layout.comment) or not numbered[start][1].strip()
        ):
            start += 1
    rest = [(n, line) for n, line in numbered[start:] if line.strip()]
    header = [(n, _cells(line, layout.delimiter)) for n, line in rest[: layout.header_rows]]
    data = [
        (n, _cells(line, layout.delimiter))
        for n, line in rest[layout.header_rows : layout.header_rows + max_rows]
    ]
    if header:
        names = (
            split_header(rest[0][1], layout.delimiter)
            if layout.delimiter != " "
            else rest[0][1].split()
        )
        while names and not names[-1]:
            names.pop()
    else:
        width = max((len(cells) for _, cells in data), default=0)
        names = [str(j + 1) for j in range(width)]
    return Lines(names, header, data)


def _stem_and_axis(name: str) -> tuple[str, str]:
    plain = re.sub(r"[\(\[].*?[\)\]]", "", name.lower())  # "Gyroscope X (deg/s)" → "gyroscope x"
    plain = re.sub(r"[^a-z0-9]", "", plain)
    if not plain:
        return "", ""
    if plain[-1] in "xyzw":
        return plain[:-1], plain[-1]
    if plain[0] in "xyzw" and len(plain) > 1:  # "x_gyro"
        return plain[1:], plain[0]
    return plain, ""


def _family(stem: str) -> str | None:
    for family, stems in _STEMS:
        if stem in stems or any(len(s) > 2 and stem.startswith(s) for s in stems):
            return family
    return None


def unit_in(name: str) -> str | None:
    """A unit written in a column name or a units row: ``(deg/s)``, ``[ms]``, ``_ns`` …"""
    found = re.findall(r"[\(\[]([^\)\]]+)[\)\]]", name)
    words = [w.strip().lower() for w in found] or [name.strip().lower()]
    tail = re.search(r"_(ms|us|ns|s|sec)$", name.strip().lower())
    if tail:
        words.append(tail.group(1))
    for word in words:
        if word in _UNIT_WORDS:
            return _UNIT_WORDS[word]
    return None


@dataclass
class MappingGuess:
    """Column indices (from 0; None: not found) and units, for the dialog to start from."""

    time: int | None = None
    time_unit: str = "s"
    sensors: dict = field(default_factory=dict)  # "gyro" → ([i, j, k], unit)
    quat: list | None = None  # [w, x, y, z] indices
    pos: list | None = None
    pos_unit: str = "m"


def guess_time_unit(values: np.ndarray) -> str:
    """The time unit that makes the median step of ``values`` most like an IMU's (10 ms)."""
    steps = np.diff(values[np.isfinite(values)])
    steps = steps[steps > 0]
    if not steps.size:
        return "s"
    step = float(np.median(steps))
    return min(TIME_UNITS, key=lambda unit: abs(np.log10(step * _TIME_FACTORS[unit] / 0.01)))


def _unit_from_values(sensor: str, values: np.ndarray) -> str:
    norm = np.linalg.norm(values, axis=1)
    norm = norm[np.isfinite(norm)]
    if not norm.size:
        return UNITS[sensor][0]
    typical = float(np.median(norm))
    if sensor == "acc":
        return "m/s2" if typical > 3.0 else "g"
    if sensor == "mag":
        if typical > 2000:
            return "nT"
        if typical > 5:
            return "uT"
        return "gauss" if typical > 0.05 else "uT"
    return (
        "deg/s"
        if float(np.max(np.abs(values[np.isfinite(values)]), initial=0.0)) > 20.0
        else "rad/s"
    )


def guess_mapping(lines: Lines) -> MappingGuess:
    """Which column is the time, each sensor's x, y, z and a reference's, from names and values."""
    guess = MappingGuess()
    values = lines.values()
    units_row = lines.header[1][1] if len(lines.header) > 1 else []
    found: dict = {}
    for j, name in enumerate(lines.names):
        stem, axis = _stem_and_axis(name)
        if (
            guess.time is None
            and (
                stem.startswith("time") or "stamp" in stem or stem in ("t", "ts", "sec", "seconds")
            )
            and not axis
        ):
            guess.time = j
            continue
        if axis == "w" or stem in (
            "q",
            "quat",
            "quaternion",
            "orientation",
            "qw",
            "qx",
            "qy",
            "qz",
        ):
            key = "quat"
        elif stem in ("p", "pos", "position"):
            key = "pos"
        else:
            key = _family(stem)
        if key and axis:
            found.setdefault(key, {}).setdefault(axis, j)
    if guess.time is not None:
        unit = unit_in(lines.names[guess.time]) or (
            unit_in(units_row[guess.time]) if guess.time < len(units_row) else None
        )
        guess.time_unit = unit if unit in TIME_UNITS else guess_time_unit(values[:, guess.time])
    for sensor in SENSORS:
        axes = found.get(sensor, {})
        if all(a in axes for a in "xyz"):
            columns = [axes[a] for a in "xyz"]
            named = {unit_in(lines.names[j]) for j in columns} | {
                unit_in(units_row[j]) for j in columns if j < len(units_row)
            }
            named = [u for u in named if u in UNITS[sensor]]
            if sensor == "mag" and "g" in {unit_in(lines.names[j]) for j in columns}:
                named = ["gauss"]
            unit = named[0] if len(named) == 1 else _unit_from_values(sensor, values[:, columns])
            guess.sensors[sensor] = (columns, unit)
    quat = found.get("quat", {})
    if all(a in quat for a in "wxyz"):
        guess.quat = [quat[a] for a in "wxyz"]
        pos = found.get("pos", {})
        if all(a in pos for a in "xyz"):
            guess.pos = [pos[a] for a in "xyz"]
            written = {
                (unit_in(units_row[j]) if j < len(units_row) else None) or unit_in(lines.names[j])
                for j in guess.pos
            }
            guess.pos_unit = "mm" if written == {"mm"} else "m"
    return guess
