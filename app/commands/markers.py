"""``imuscope markers LOG [--add TIME[=NOTE]]… [--note N=TEXT]… [--remove N]… [--import CSV] [--json]``:
a log's markers with their notes, listed and changed headless, as the window's Markers dialog does.

Changes go into the markers file beside the log (``imuscope.core.logs.markers``), never into the log; they are
made in this order: removed, noted, added (``--add`` then ``--import``), and all are checked before
anything is written, so a wrong one changes nothing. ``--import`` takes a CSV of ``time_s,note``
rows (a header line and a note are optional): the events of a video's annotation, a stopwatch's
laps. Times are seconds on the log's clock (what its ``time_s`` column and the window show).
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from pathlib import Path

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log
from imuscope.core.logs.markers import (
    Marker,
    clean_note,
    log_markers,
    marker_record,
    marker_text,
    recorded_markers,
    save_markers,
    sidecar_path,
    with_added,
    with_note,
    without,
)


MAX_EVENTS_BYTES = 16 * 1024 * 1024  # a video's annotation is kilobytes


def _number(text: str, what: str) -> int:
    try:
        number = int(text)
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not a marker number") from None
    return number


def _time(text: str, what: str, span: tuple[float, float]) -> float:
    try:
        time_s = float(text)
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not a time in seconds") from None
    if not math.isfinite(time_s) or not span[0] <= time_s <= span[1]:
        raise ValueError(f"{what}: {text} s is outside the log ({span[0]:.3f}–{span[1]:.3f} s)")
    return time_s


def imported_events(path, span: tuple[float, float]) -> list[tuple[float, str]]:
    """(time_s, note) of each row of a CSV of events; LogFormatError naming the file and line."""
    from imuscope.core.files.inputs import read_capped

    path = Path(path)
    data = read_capped(
        path, MAX_EVENTS_BYTES, "CSV of events"
    )  # a FIFO, /dev/zero: refused, never waited on
    try:
        rows = list(csv.reader(io.StringIO(data.decode("utf-8"), newline="")))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise LogFormatError(path, str(exc)) from exc
    events = []
    for line, row in enumerate(rows, start=1):
        if not row or not "".join(row).strip():
            continue
        if line == 1 and row[0].strip().lower() in ("time_s", "time", "t"):
            continue  # a header line
        try:
            events.append((_time(row[0].strip(), "time", span), clean_note(",".join(row[1:]))))
        except ValueError as exc:
            raise LogFormatError(path, str(exc), line=line) from None
    return events


def changed_markers(markers, recorded, args, span) -> list[Marker]:
    """``markers`` with the command line's changes (ValueError names a wrong one)."""
    markers = list(markers)
    known = {m.number for m in markers}
    for text in args.remove or ():
        number = _number(text, "--remove")
        if number not in known:
            raise ValueError(f"--remove: the log shows no marker {number}")
        markers = without(markers, number)
        known.discard(number)
    for text in args.note or ():
        number_text, separator, note = text.partition("=")
        if not separator:
            raise ValueError(f"--note: {text!r} is not NUMBER=TEXT")
        number = _number(number_text, "--note")
        if number not in known:
            raise ValueError(f"--note: the log shows no marker {number}")
        markers = with_note(markers, number, note)
    added = []
    for text in args.add or ():
        time_text, _, note = text.partition("=")
        added.append((_time(time_text, "--add", span), clean_note(note)))
    if args.import_csv:
        added += imported_events(args.import_csv, span)
    for time_s, note in added:
        markers, _ = with_added(markers, recorded, time_s, note)
    return markers


def run(args) -> int:
    try:
        block = open_log(args.input).read_all()
    except LogFormatError as exc:
        print(f"imuscope markers: {exc}", file=sys.stderr)
        return 2
    if len(block) == 0:
        print(f"imuscope markers: {args.input}: the log holds no samples", file=sys.stderr)
        return 2
    recorded = recorded_markers(block)
    markers, problem = log_markers(block, args.input)
    editing = bool(args.add or args.note or args.remove or args.import_csv)
    if problem and editing:
        print(
            f"imuscope markers: {problem}; mend or remove it to change the markers", file=sys.stderr
        )
        return 2
    written = None
    if editing:
        span = (float(block.time_s[0]), float(block.time_s[-1]))
        try:
            markers = changed_markers(markers, recorded, args, span)
        except LogFormatError as exc:
            print(f"imuscope markers: {exc}", file=sys.stderr)
            return 2
        except ValueError as exc:  # a change that does not fit this log: the log named
            print(f"imuscope markers: {args.input}: {exc}", file=sys.stderr)
            return 2
        try:
            written = save_markers(args.input, markers, recorded)
        except OSError as exc:
            print(
                f"imuscope markers: {sidecar_path(args.input)}: cannot write: {exc.strerror or exc}",
                file=sys.stderr,
            )
            return 2
    sidecar = sidecar_path(args.input)
    if args.json:
        print(
            json.dumps(
                {
                    "log": str(args.input),
                    "markers_file": str(sidecar) if sidecar.is_file() else None,
                    "problem": problem,
                    "markers": [marker_record(m) for m in markers],
                }
            )
        )
        return 0
    if problem:
        print(f"imuscope markers: warning: {problem}", file=sys.stderr)
    print(
        f"{args.input}: {len(markers)} marker{'s' * (len(markers) != 1)}"
        + (f" (saved in {written.name})" if written else "")
    )
    for m in markers:
        print("  " + marker_text(m.number, m.time_s, m.note, not m.recorded))
    return 0
