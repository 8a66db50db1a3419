"""``imuscope info IN… [--json]``: what each log holds — format, length, sample interval, the
share of valid readings per sensor, its reference, markers and header (``imuscope.core.logs.facts``).

The text is for people; ``--json`` is for scripts: numbers as numbers, snake_case keys, e.g.
``"valid_readings": {"accelerometer": {"count": 1250, "fraction": 1.0}}`` and
``"reference": ["attitude", "position"]`` (empty when none). The header is given as the log holds it."""

from __future__ import annotations

import json
import sys

from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import json_safe
from imuscope.core.logs import open_log
from imuscope.core.logs.facts import log_facts
from imuscope.core.logs.markers import marker_text

LONGEST_VALUE = 100  # characters of a header value in the text view (--json has them whole)


def _short(value) -> str:
    text = value if isinstance(value, str) else json.dumps(value)
    text = " ".join(text.split())  # a multi-line description on one line
    return text if len(text) <= LONGEST_VALUE else text[: LONGEST_VALUE - 1] + "…"


def text_lines(facts: dict) -> list[str]:
    interval = facts["sample interval_ms"]
    lines = [
        facts["file"],
        f"  format           {facts.get('format')}",
        f"  samples          {facts['samples']:,} over {facts['duration_s']:.3f} s",
        f"  sample interval  {interval['median']} ms median, longest step {interval['longest step']} ms",
        "  valid readings   "
        + ", ".join(f"{name} {share}" for name, share in facts["valid readings"].items()),
        f"  reference        {facts['reference']}",
        f"  markers          {facts['markers']}",
    ]
    lines += [
        "    " + marker_text(m["number"], m["time_s"], m["note"], m["from"] == "added")
        for m in facts.get("marker list", [])
    ]
    if facts.get("markers file problem"):
        lines.append(f"  markers file     {facts['markers file problem']}")
    for key, value in facts["header"].items():
        lines.append(f"  header {key}: {_short(value)}")
    lines += [f"  warning          {warning}" for warning in facts.get("warnings", [])]
    return lines


def json_facts(facts: dict, block) -> dict:
    """The facts for scripts: every figure a number (the counts from ``block``), snake_case keys."""
    import numpy as np

    from imuscope.core.analysis.truth import reference_names

    interval = facts["sample interval_ms"]
    out = {"file": facts["file"]}
    if "format" in facts:
        out["format"] = facts["format"]
    out.update(
        {
            "samples": facts["samples"],
            "duration_s": facts["duration_s"],
            "sample_interval_ms": {
                "median": interval["median"],
                "longest_step": interval["longest step"],
            },
            "valid_readings": {
                name: {
                    "count": int(np.count_nonzero(valid)),
                    "fraction": float(np.mean(valid)) if len(block) else None,
                }
                for name, valid in (
                    ("accelerometer", block.acc_valid),
                    ("gyroscope", block.gyro_valid),
                    ("compass", block.mag_valid),
                )
            },
            "reference": list(reference_names(block)),
            "markers": facts["markers"],
            "marker_list": facts.get("marker list", []),
        }
    )
    if facts.get("markers file problem"):
        out["markers_file_problem"] = facts["markers file problem"]
    out["warnings"] = facts.get("warnings", [])
    out["header"] = facts["header"]
    return out


def run(args) -> int:
    records, failed = [], False
    for path in args.inputs:
        try:
            reader = open_log(path, column_map=getattr(args, "map", None))
            block = reader.read_all()
            facts = log_facts(
                path, getattr(reader, "header", {}) or {}, block, getattr(reader, "format", None)
            )
            facts["warnings"] = list(
                getattr(reader, "warnings", [])
            )  # likely unit mistakes (imuscope.core.logs.checks)
        except (LogFormatError, OSError) as exc:
            print(f"imuscope info: {exc}", file=sys.stderr)
            failed = True
            continue
        if args.json:
            records.append(json_facts(facts, block))
        else:
            print(*text_lines(facts), sep="\n")
    if args.json:
        print(json.dumps({"logs": json_safe(records)}, default=str, allow_nan=False))
    return 2 if failed else 0
