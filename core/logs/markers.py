"""A log's markers with their notes: the moments marked while recording and those added later.

    markers, problem = log_markers(block, log_path)      # for a replay, a report, ``imuscope info``
    save_markers(log_path, markers)                       # after the user edited them

A recording made in the app marks moments in its ``marker`` column (``imuscope.core.logs.csv_v1_columns``): the
marker's number on the sample recorded right after M was pressed. What a user says about a marker,
and the markers added on replay, live beside the log in ``<log name>.markers.json``, so the log
itself is never rewritten (a recording stays byte for byte what the device gave):

    {"imuscope_markers": 1, "log": "walk.csv",
     "markers": [{"number": 1, "time_s": 2.004, "note": "start of the walk"},
                 {"number": 4, "time_s": 31.5, "note": "added on replay"}],
     "removed": [2]}

An entry whose number is one of the log's recorded markers gives it its note (the log's time
counts); any other entry is a marker of its own at ``time_s``. ``removed`` hides recorded markers
(the column keeps them). A damaged file never stops a replay: the recorded markers are shown and
the problem is reported (file and entry named).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import dumps, load_json_file
from imuscope.core.logs.csv_v1_columns import MARKER_COLUMN

MARKERS_MARK = "imuscope_markers"
MARKERS_VERSION = 1
SIDECAR_SUFFIX = ".markers.json"
MAX_NOTE_CHARS = 200  # a note names a moment; a paragraph belongs elsewhere
LABEL_NOTE_CHARS = (
    18  # of it beside a marker's line: neighbouring labels in a narrow plot must not run together
)


@dataclass(frozen=True)
class Marker:
    """One marker: its number (1, 2, …), its time (s, the log's clock), what the user noted, and
    whether the log's own column holds it (``recorded``) or it was added afterwards."""

    number: int
    time_s: float
    note: str = ""
    recorded: bool = False

    @property
    def label(self) -> str:
        """What a plot writes beside its line: the number, then the note's start."""
        if not self.note:
            return str(self.number)
        note = (
            self.note
            if len(self.note) <= LABEL_NOTE_CHARS
            else self.note[: LABEL_NOTE_CHARS - 1] + "…"
        )
        return f"{self.number} {note}"


def marker_record(marker: Marker) -> dict:
    """A marker as JSON (``imuscope info`` and ``imuscope markers``): number, time, note, from."""
    return {
        "number": marker.number,
        "time_s": round(marker.time_s, 6),
        "note": marker.note,
        "from": "log" if marker.recorded else "added",
    }


def marker_text(number: int, time_s: float, note: str, added: bool) -> str:
    """One line for people: "  3 at 12.500 s  turn left  (added)"."""
    return (
        f"{number:>3} at {time_s:.3f} s"
        + (f"  {note}" if note else "")
        + ("  (added)" if added else "")
    )


def sidecar_path(log_path) -> Path:
    """Where the markers of ``log_path`` are kept: ``walk.csv`` → ``walk.csv.markers.json``."""
    log_path = Path(log_path)
    return log_path.with_name(log_path.name + SIDECAR_SUFFIX)


def clean_note(text) -> str:
    """A note as stored: one line (line breaks and tabs become spaces), trimmed, at most
    MAX_NOTE_CHARS characters."""
    text = " ".join(str(text).split())
    return text[:MAX_NOTE_CHARS]


def recorded_markers(block) -> list[Marker]:
    """The markers of the log's ``marker`` column, in time order."""
    marks = block.extra.get(MARKER_COLUMN)
    if marks is None:
        return []
    marks = np.asarray(marks, dtype=float)
    at = np.flatnonzero(np.isfinite(marks) & (marks > 0))
    return [Marker(int(marks[i]), float(block.time_s[i]), recorded=True) for i in at]


def read_markers_file(path) -> tuple[dict[int, tuple[float, str]], set[int]]:
    """({number: (time_s, note)}, removed numbers) of a markers file; LogFormatError naming the
    file and the entry when it is not one."""
    path = Path(path)
    data = load_json_file(path, max_bytes=4 * 1024 * 1024)
    if not isinstance(data, dict) or data.get(MARKERS_MARK) != MARKERS_VERSION:
        raise LogFormatError(
            path, f"not an imuscope markers file (no {MARKERS_MARK!r}: {MARKERS_VERSION})"
        )
    entries = data.get("markers", [])
    if not isinstance(entries, list):
        raise LogFormatError(path, "'markers' must be a list")
    notes: dict[int, tuple[float, str]] = {}
    for index, entry in enumerate(entries, start=1):
        where = f"marker entry {index}"
        if not isinstance(entry, dict):
            raise LogFormatError(path, f"{where} is not an object")
        number, time_s, note = entry.get("number"), entry.get("time_s"), entry.get("note", "")
        if not isinstance(number, int) or isinstance(number, bool) or number < 1:
            raise LogFormatError(
                path, f"{where}: 'number' must be a whole number ≥ 1, not {number!r}"
            )
        if (
            not isinstance(time_s, (int, float))
            or isinstance(time_s, bool)
            or not math.isfinite(time_s)
        ):
            raise LogFormatError(
                path,
                f"{where} (marker {number}): 'time_s' must be a number of seconds, not {time_s!r}",
            )
        if not isinstance(note, str):
            raise LogFormatError(
                path, f"{where} (marker {number}): 'note' must be text, not {note!r}"
            )
        if number in notes:
            raise LogFormatError(path, f"{where}: marker {number} is listed twice")
        notes[number] = (float(time_s), clean_note(note))
    removed = data.get("removed", [])
    if not isinstance(removed, list) or not all(
        isinstance(n, int) and not isinstance(n, bool) for n in removed
    ):
        raise LogFormatError(path, "'removed' must be a list of marker numbers")
    from imuscope.core.files.schema import MARKERS, check_file

    check_file(
        MARKERS, data, path
    )  # the declared ranges (imuscope.core.files.schema), after the messages above
    return notes, set(removed)


def merge_markers(
    recorded: list[Marker], notes: dict[int, tuple[float, str]], removed=()
) -> list[Marker]:
    """The markers to show: the recorded ones with their notes (less the removed), then the added
    ones; in time order (by number at the same time)."""
    numbers = {m.number for m in recorded}
    shown = [
        replace(m, note=notes.get(m.number, (0.0, ""))[1])
        for m in recorded
        if m.number not in removed
    ]
    shown += [
        Marker(number, time_s, note)
        for number, (time_s, note) in notes.items()
        if number not in numbers
    ]
    return in_time_order(shown)


def log_markers(block, log_path=None) -> tuple[list[Marker], str | None]:
    """(markers of the log, with the notes beside it; the problem with its markers file or None)."""
    recorded = recorded_markers(block)
    path = None if log_path is None else sidecar_path(log_path)
    if path is None or not path.is_file():
        return recorded, None
    try:
        notes, removed = read_markers_file(path)
    except LogFormatError as exc:
        return recorded, f"{exc} — showing the markers recorded in the log only"
    return merge_markers(recorded, notes, removed), None


def marker_spans(
    markers, start_s: float = -math.inf, stop_s: float = math.inf
) -> list[tuple[Marker, Marker]]:
    """The stretches the markers mark out: each marker with the next one in time, of the markers
    from ``start_s`` to ``stop_s`` (s); markers at the same time make no stretch."""
    inside = in_time_order(m for m in markers if start_s <= m.time_s <= stop_s)
    return [(a, b) for a, b in zip(inside, inside[1:]) if b.time_s > a.time_s]


def marker_segments(markers, results) -> list[tuple]:
    """[(marker, the next one, the imuscope.core.motion.distance.TrajectorySummary between them)] of ``results``
    (imuscope.core.logs.results.Results), for the markers within its time span."""
    from imuscope.core.motion.distance import summaries_between

    time_s = results.time_s
    if len(time_s) == 0:
        return []
    spans = marker_spans(markers, float(time_s[0]), float(time_s[-1]))
    summaries = summaries_between(
        time_s, results.pos_m, results.vel_mps, [(a.time_s, b.time_s) for a, b in spans]
    )
    return [(a, b, summary) for (a, b), summary in zip(spans, summaries)]


def next_number(markers, recorded=()) -> int:
    """The number a new marker gets: one above every number in use (shown or hidden)."""
    used = [m.number for m in markers] + [m.number for m in recorded]
    return max(used, default=0) + 1


# --- changing the markers shown (the window's Markers dialog and ``imuscope markers`` alike) ----
def in_time_order(markers) -> list[Marker]:
    return sorted(markers, key=lambda m: (m.time_s, m.number))


def with_added(markers, recorded, time_s: float, note: str = "") -> tuple[list[Marker], Marker]:
    """``markers`` and a new one at ``time_s`` (numbered past every number in use), in time order;
    and the new marker."""
    marker = Marker(next_number(markers, recorded), float(time_s), clean_note(note))
    return in_time_order([*markers, marker]), marker


def with_note(markers, number: int, note: str) -> list[Marker]:
    """``markers`` with marker ``number``'s note replaced ("" takes it away)."""
    return [replace(m, note=clean_note(note)) if m.number == number else m for m in markers]


def without(markers, number: int) -> list[Marker]:
    """``markers`` less marker ``number`` (a recorded one is then listed as removed when saved)."""
    return [m for m in markers if m.number != number]


def markers_document(log_name: str, markers, recorded=()) -> dict:
    """The markers file's content for ``markers`` (what is shown) against the log's ``recorded``
    ones: every note and added marker, and the recorded numbers no longer shown."""
    shown = {m.number for m in markers}
    entries = [
        {"number": m.number, "time_s": round(float(m.time_s), 6), "note": clean_note(m.note)}
        for m in sorted(markers, key=lambda m: m.number)
        if m.note or not m.recorded
    ]
    removed = sorted(m.number for m in recorded if m.number not in shown)
    document = {MARKERS_MARK: MARKERS_VERSION, "log": log_name, "markers": entries}
    if removed:
        document["removed"] = removed
    return document


def save_markers(log_path, markers, recorded=()) -> Path | None:
    """Write the markers file of ``log_path`` atomically (temp file + rename) from the markers
    shown and the log's ``recorded`` ones; when there is nothing to keep (no note, nothing added
    or removed) the file is removed instead. Returns the file written, or None."""
    path = sidecar_path(log_path)
    document = markers_document(Path(log_path).name, markers, recorded)
    if not document["markers"] and "removed" not in document:
        path.unlink(missing_ok=True)
        return None
    from imuscope.core.files.outputs import replace_when_complete

    text = dumps(document, indent=2, ensure_ascii=False) + "\n"
    replace_when_complete(path, lambda partial: partial.write_text(text, encoding="utf-8"))
    return path
