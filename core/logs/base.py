"""What every log reader offers (the LogReader protocol) and a reader over in-memory arrays.

A reader is opened by :func:`imuscope.core.logs.open_log`, which parses enough of the file to fail early
on a bad header. ``iter_blocks`` then streams :class:`~imuscope.core.samples.SampleBlock` s; it can be
called again (each call starts from the beginning, or from ``start_s``), which is how replay
loops and seeks. ``warnings`` collects the problems that did not stop the read (a truncated last
line, infinite values treated as missing, …) as text for the status bar and the CLI.
"""

from __future__ import annotations

import json
from typing import Iterator, Protocol, runtime_checkable

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import json_safe, loads_strict
from imuscope.core.samples import SampleBlock

DEFAULT_CHUNK_SAMPLES = 4096


@runtime_checkable
class LogReader(Protocol):
    path: str
    format: str  # "csv-v1", "xio-csv", "broad-mat", "broad-hdf5", "vqf-npz"
    header: dict
    warnings: list

    def iter_blocks(
        self, chunk_samples: int = DEFAULT_CHUNK_SAMPLES, start_s: float | None = None
    ) -> Iterator[SampleBlock]: ...

    def read_all(self) -> SampleBlock: ...


SENSOR_VALUES = {"acc": "acc_g", "gyro": "gyro_dps", "mag": "mag_gauss"}
TRUTH_LIMITS = {
    "true_quat": 1.5,
    "true_pos_m": 1e7,
}  # a unit quaternion's parts; metres (beyond: the Moon)


def without_impossible_readings(block: SampleBlock, limits: dict | None = None):
    """(block, how many readings were impossible): a reading beyond what any sensor can give
    (``limits``, default ``imuscope.core.files.schema.PHYSICAL_LIMITS``: 1e308 g, a corrupt cell) becomes missing — NaN and invalid,
    like an empty cell, so it is bridged and counted, never integrated — and so does a reference
    value no reference can hold. The block itself when nothing is impossible."""
    from dataclasses import replace

    from imuscope.core.files.schema import PHYSICAL_LIMITS

    limits = limits or PHYSICAL_LIMITS
    changes, impossible = {}, 0
    for sensor, name in SENSOR_VALUES.items():
        values = getattr(block, name)
        beyond = np.abs(values) > limits[sensor]  # NaN compares False: missing stays missing
        if beyond.any():
            rows = beyond.any(axis=1)
            impossible += int(beyond.sum())
            changes[name] = np.where(rows[:, None], np.nan, values)
            changes[f"{sensor}_valid"] = getattr(block, f"{sensor}_valid") & ~rows
    for name, limit in TRUTH_LIMITS.items():
        values = getattr(block, name)
        if values is not None:
            beyond = np.abs(values) > limit
            if beyond.any():
                impossible += int(beyond.sum())
                changes[name] = np.where(beyond.any(axis=1)[:, None], np.nan, values)
    return (replace(block, **changes) if changes else block), impossible


def parse_header_value(text: str):
    """A ``# key: value`` value: JSON when it parses as *strict* JSON (no NaN/Infinity, no repeated
    keys: see imuscope.core.files.jsonio), else the text itself."""
    text = text.strip()
    if not text:
        return ""
    if text[0] not in '[{"-0123456789tfn':
        return text  # cannot be JSON: skip the parser
    try:
        return loads_strict(text)
    except LogFormatError:
        return text


def format_header_value(value) -> str:
    """The text written after ``# key: `` (compact JSON for containers, text for strings)."""
    if isinstance(value, str):
        if "\n" in value or "\r" in value or value != value.strip():
            return json.dumps(value)  # a JSON string keeps newlines and spaces safe on one line
        return value
    return json.dumps(
        json_safe(value), separators=(",", ":"), default=_json_default, allow_nan=False
    )


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


class BaseLogReader:
    """Shared behaviour: read_all, context manager, warnings, start_s filtering."""

    format = "unknown"

    def __init__(self, path):
        self.path = str(path)
        self.header: dict = {}
        self.warnings: list[str] = []

    MAX_WARNINGS = 50

    def warn(self, message: str) -> None:
        """Record a problem that did not stop the read (bounded: a bad file cannot grow it forever)."""
        if message in self.warnings:
            return
        if len(self.warnings) < self.MAX_WARNINGS:
            self.warnings.append(message)
        elif len(self.warnings) == self.MAX_WARNINGS:
            self.warnings.append(f"{self.path}: more warnings not shown")

    def _iter_chunks(
        self, chunk_samples: int, start_s: float | None = None
    ) -> Iterator[SampleBlock]:
        """Blocks in order; ``start_s`` is a hint: a reader may begin anywhere at or before it."""
        raise NotImplementedError

    def _possible_only(self, block: SampleBlock) -> SampleBlock:
        """``block`` with the readings no sensor can make as missing, and a warning counting them."""
        from imuscope.core.files.schema import physical_limits

        block, impossible = without_impossible_readings(block, physical_limits(self.header))
        if impossible:
            self.warn(
                f"{self.path}: readings beyond the sensor's range treated as missing ({impossible} between "
                f"{block.time_s[0]:.3f} s and {block.time_s[-1]:.3f} s)"
            )
        return block

    def end_time_s(self) -> float | None:
        """The time of the last sample when it can be known cheaply (for a replay slider), else None."""
        return None

    def iter_blocks(
        self, chunk_samples: int = DEFAULT_CHUNK_SAMPLES, start_s: float | None = None
    ) -> Iterator[SampleBlock]:
        """Blocks of at most ``chunk_samples`` samples, in time order, from ``start_s`` (if given)."""
        chunk_samples = max(1, int(chunk_samples))
        for block in self._iter_chunks(chunk_samples, start_s):
            block = self._possible_only(block)
            if start_s is not None:
                if len(block) and block.time_s[-1] < start_s:
                    continue
                block = block.slice_time(start_s, None)
                start_s = None
            if len(block):
                yield block

    def read_all(self) -> SampleBlock:
        """The whole log, or its first ``imuscope.core.memory.max_samples_in_memory()`` samples with a
        warning saying where it stopped (a small .csv.gz can expand to more rows than memory holds)."""
        from imuscope.core.memory import MAX_SAMPLES_VARIABLE, max_samples_in_memory

        cap = max_samples_in_memory()
        blocks, held = [], 0
        for block in self.iter_blocks(65536):
            if held + len(block) > cap:
                if cap > held:
                    blocks.append(block.take(slice(0, cap - held)))
                self.warn(
                    f"{self.path}: read stopped after {cap:,} samples ({blocks[-1].time_s[-1]:.3f} s): the log "
                    f"holds more than this machine can hold at once (${MAX_SAMPLES_VARIABLE}); take a stretch "
                    f"with --start-s/--stop-s, or split it with imuscope convert"
                )
                break
            blocks.append(block)
            held += len(block)
        return SampleBlock.concat(blocks)

    def close(self) -> None:
        """Readers hold no open file between calls; kept for symmetry with devices."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.format} {self.path!r}>"


class ArrayLogReader(BaseLogReader):
    """A reader over a block already in memory (imports of formats that cannot stream: .mat, .npz)."""

    def __init__(self, path, block: SampleBlock, header: dict, format_name: str):
        super().__init__(path)
        self.format = format_name
        self.header = header
        self._block = self._possible_only(block) if len(block) else block

    def _iter_chunks(
        self, chunk_samples: int, start_s: float | None = None
    ) -> Iterator[SampleBlock]:
        first = (
            0 if start_s is None else int(np.searchsorted(self._block.time_s, start_s, side="left"))
        )
        for start in range(first, len(self._block), chunk_samples):
            yield self._block.take(slice(start, start + chunk_samples))

    def read_all(self) -> SampleBlock:
        return self._block

    def end_time_s(self) -> float | None:
        return float(self._block.time_s[-1]) if len(self._block) else None
