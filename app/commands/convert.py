"""``imuscope convert IN OUT.csv [--start-s S] [--stop-s S]``: any log the app reads, written as
a CSV v1 log (``.csv.gz`` compresses) that replays, calibrates and processes like a recording.

The samples keep their units as imuscope reads them (g, °/s, G; a BROAD or x-io file converted
from its own) to the log format's resolution (time 1 µs, acc 1 µg, gyro 1e-4 °/s, compass 1 µG,
finer than the 1056 resolves), with the reference when the source has one (BROAD's motion capture, a simulator's
truth) and its other columns. The header is the source's, plus ``converted_from`` and its
``source_format``, and ``cut_range_s`` for a stretch. CSV sources stream in chunks, so a
file of any size converts in bounded memory. The output is written beside its final name and
put in place only when complete, so a failure leaves no half-written log.
"""

from __future__ import annotations

import sys
from pathlib import Path

from imuscope.core.files.outputs import replace_when_complete
from imuscope.core.errors import LogFormatError
from imuscope.core.logs import CsvV1Writer, open_log

CHUNK_SAMPLES = 65536


def run(args) -> int:
    out = Path(args.out)
    if not out.name.endswith((".csv", ".csv.gz")):
        print(
            f"imuscope convert: {out}: the output is a CSV v1 log: name it .csv or .csv.gz",
            file=sys.stderr,
        )
        return 2
    try:
        reader = open_log(args.input, column_map=getattr(args, "map", None))
    except LogFormatError as exc:
        print(f"imuscope convert: {exc}", file=sys.stderr)
        return 2
    header = {
        key: value
        for key, value in (getattr(reader, "header", {}) or {}).items()
        if key not in ("converted_from", "cut_range_s")
    }
    header["converted_from"] = Path(args.input).name
    header.setdefault("source_format", getattr(reader, "format", None))
    if args.start_s is not None or args.stop_s is not None:
        header["cut_range_s"] = (
            f"{args.start_s if args.start_s is not None else '-'} to "
            f"{args.stop_s if args.stop_s is not None else '-'}"
        )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(
            f"imuscope convert: {out}: cannot create the folder {out.parent}: {exc.strerror or exc}",
            file=sys.stderr,
        )
        return 2
    try:
        samples = replace_when_complete(out, lambda partial: _write(reader, header, partial, args))
    except LogFormatError as exc:
        print(f"imuscope convert: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"imuscope convert: {out}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"{out}: {samples:,} samples from {args.input}", file=sys.stderr)
    return 0


def _write(reader, header: dict, path: Path, args) -> int:
    """The stretch of ``reader``'s log into ``path``; how many samples (none: LogFormatError)."""
    start_s, stop_s = args.start_s, args.stop_s
    samples = 0
    with CsvV1Writer(path, header) as writer:
        for block in reader.iter_blocks(CHUNK_SAMPLES, start_s=start_s):
            if start_s is not None or stop_s is not None:
                block = block.slice_time(start_s, stop_s)
            if len(block):
                writer.write(block)
                samples += len(block)
            elif stop_s is not None and samples:
                break  # past the stretch
    if samples == 0:
        stretch = "".join(
            part
            for part, given in (
                (f" from {start_s} s", start_s is not None),
                (f" before {stop_s} s", stop_s is not None),
            )
            if given
        )
        raise LogFormatError(args.input, f"no samples{stretch}")
    return samples
