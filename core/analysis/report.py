"""A log as one self-contained HTML page: what it holds, how it was processed, where the
trajectory went and, with a reference, how good every engine is on it. Charts are inline SVG
(``imuscope.core.analysis.svg_chart``), so the page needs nothing else to open, print or mail; every text that
comes from the file (its header, its name) is escaped.

    page = log_report(path, block, header, results, log_format, processing, scores)

What ``imuscope report`` writes, and the window's File → Save report… for a loaded log.
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from html import escape

import numpy as np


from imuscope.core import __version__
from imuscope.core.frames import quat_to_euler_deg
from imuscope.core.motion.gait import describe_gait, walk_gait
from imuscope.core.logs.facts import log_facts
from imuscope.core.logs.markers import log_markers, marker_segments
from imuscope.core.analysis.scoring import SCORE_COLUMNS, best_rows, figure_text
from imuscope.core.analysis.svg_chart import Series, line_chart, xy_chart
from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory
from imuscope.core.analysis.truth import (
    aligned_reference_position,
    attitude_errors_deg,
    has_reference_attitude,
    has_reference_position,
)

X, Y, Z, W = "#e8514a", "#3a9e4f", "#2a6fdb", "#444"

STYLE = """
body { font-family: sans-serif; margin: 24px auto; max-width: 800px; color: #222; }
h1 { font-size: 20px; margin-bottom: 4px; } h2 { font-size: 16px; margin-top: 28px; }
table { border-collapse: collapse; font-size: 13px; margin: 6px 0; }
td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
td.n { text-align: right; font-variant-numeric: tabular-nums; } .best { font-weight: bold; }
.note { color: #555; font-size: 12px; } svg { display: block; margin: 8px 0; }
ul.warn { background: #fbf3e0; border-left: 4px solid #c98a12; padding: 8px 8px 8px 28px; font-size: 13px; }
"""


def _rows(pairs) -> str:
    return "".join(f"<tr><th>{escape(str(k))}</th><td>{escape(str(v))}</td></tr>" for k, v in pairs)


def _value(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value, default=str)
    return "–" if value is None else str(value)


def _facts_table(facts: dict) -> str:
    interval = facts["sample interval_ms"]
    return (
        "<table>"
        + _rows(
            [
                ("file", facts["file"]),
                ("format", facts.get("format") or "–"),
                ("samples", f"{facts['samples']:,} over {facts['duration_s']:.3f} s"),
                (
                    "sample interval",
                    f"{interval['median']} ms median, longest step {interval['longest step']} ms",
                ),
                (
                    "valid readings",
                    ", ".join(f"{k} {v}" for k, v in facts["valid readings"].items()),
                ),
                ("reference", facts["reference"]),
                ("markers", facts["markers"]),
            ]
        )
        + "</table>"
        + _markers_table(facts)
    )


def _markers_table(facts: dict) -> str:
    """The markers with their notes (a note is the user's text: escaped)."""
    markers = facts.get("marker list", [])
    problem = facts.get("markers file problem")
    note = f'<p class="note">{escape(problem)}</p>' if problem else ""
    if not markers:
        return note
    rows = "".join(
        f"<tr><th>{m['number']}{' (added)' if m['from'] == 'added' else ''}</th>"
        f"<td>{m['time_s']:.3f}</td><td>{escape(m['note']) or '–'}</td></tr>"
        for m in markers
    )
    return (
        note + "<table><tr><th>marker</th><th>time (s)</th><th>note</th></tr>" + rows + "</table>"
    )


def _header_table(header: dict) -> str:
    if not header:
        return '<p class="note">The file has no header.</p>'
    return "<table>" + _rows((key, _value(value)) for key, value in header.items()) + "</table>"


def _scores_table(scores) -> str:
    best = best_rows(scores)
    head = "".join(f"<th>{escape(c.title)}</th>" for c in SCORE_COLUMNS)
    rows = []
    for r, s in enumerate(scores):
        cells = "".join(
            f'<td class="n{" best" if best.get(c) == r else ""}" title="{escape(col.description)}">'
            f"{figure_text(col.value(s), col.digits)}</td>"
            for c, col in enumerate(SCORE_COLUMNS)
        )
        rows.append(f"<tr><th>{escape(s.label)}</th>{cells}</tr>")
    return f"<table><tr><th>engine</th>{head}</tr>{''.join(rows)}</table>"


def _parameters_table(engine) -> str:
    """Every parameter of the engine that ran: its value, its default, its unit; set ones in bold."""
    values = engine.parameter_values()
    rows = []
    for p in engine.parameters:
        changed = values[p.name] != p.default
        cell = (
            f'<td class="n{" best" if changed else ""}">{escape(p.value_text(values[p.name]))}</td>'
        )
        rows.append(
            f'<tr><th title="{escape(p.description)}">{escape(p.name)}</th>{cell}'
            f'<td class="n">{escape(p.value_text(p.default))}</td><td>{escape(p.unit)}</td></tr>'
        )
    return (
        "<table><tr><th>parameter</th><th>value</th><th>default</th><th>unit</th></tr>"
        + "".join(rows)
        + "</table>"
    )


def _segments_table(segments) -> str:
    """The trajectory between each marker and the next (a note is the user's text: escaped)."""
    rows = "".join(
        f"<tr><th>{a.number} → {b.number}</th><td>{escape(a.note or '–')} → {escape(b.note or '–')}</td>"
        f'<td class="n">{a.time_s:.3f}–{b.time_s:.3f}</td><td class="n">{s.path_m:.3g}</td>'
        f'<td class="n">{s.end_to_start_m:.3g}</td><td class="n">{s.top_speed_mps:.3g}</td></tr>'
        for a, b, s in segments
    )
    return (
        "<table><tr><th>markers</th><th>notes</th><th>time (s)</th><th>path (m)</th><th>end→start (m)</th>"
        "<th>top speed (m/s)</th></tr>" + rows + "</table>"
    )


def _mounting_section(mounting: dict) -> list[str]:
    """What the ``auto`` detector took the log for, why, and what ran; its warnings."""
    from imuscope.core.motion.auto_choice import describe_mounting

    warnings = "".join(f"<li>{escape(w)}</li>" for w in mounting.get("warnings") or [])
    return [
        "<h2>Detector chosen for this log</h2>",
        f"<p>{escape(describe_mounting(mounting))}</p>",
        *([f'<p class="note">Warnings:</p><ul class="note">{warnings}</ul>'] if warnings else []),
    ]


def _warnings_list(warnings) -> str:
    """The warnings as a list the eye finds first (each is text from the reader: escaped)."""
    if not warnings:
        return ""
    items = "".join(f"<li>{escape(w)}</li>" for w in warnings)
    return f'<h2>Warnings</h2><ul class="warn">{items}</ul>'


def report_warnings(path, read_warnings, trajectory) -> list[str]:
    """What the page warns of: the reader's and the unit checks' findings (``reader.warnings``,
    the file's path taken off the front) and a trajectory no motion can make (imuscope.core.logs.checks)."""
    from imuscope.core.logs.checks import trajectory_warnings

    prefix = f"{path}: "
    found = [w[len(prefix) :] if w.startswith(prefix) else w for w in (read_warnings or [])]
    return found + trajectory_warnings(trajectory.as_dict())


def log_report(
    path,
    block,
    header: dict,
    results,
    log_format: str | None,
    processing: str,
    scores=None,
    engine=None,
    read_warnings=(),
    mounting=None,
) -> str:
    """The HTML page. ``results``: the pipeline's on ``block``; ``processing``: how, in words;
    ``scores``: ``imuscope.core.analysis.scoring`` EngineScores to tabulate (None: no table); ``engine``: the
    engine that ran, for a table of its parameters (None: none); ``read_warnings``: what reading
    the log found (``reader.warnings``), listed first with the trajectory's own warnings;
    ``mounting``: what the ``auto`` detector chose and why (``imuscope.core.motion.auto_choice.mounting_of``;
    None: nothing chosen)."""
    facts = log_facts(path, header, block, log_format)
    t = results.time_s
    trajectory = summarise_trajectory(t, results.pos_m, results.vel_mps)
    warnings = report_warnings(path, read_warnings, trajectory)
    euler = quat_to_euler_deg(results.quat)
    charts = [
        line_chart(
            block.time_s,
            [
                Series(f"acc {a}", block.acc_g[:, i], c)
                for i, (a, c) in enumerate(zip("xyz", (X, Y, Z)))
            ],
            "Accelerometer",
            "g",
        ),
        line_chart(
            block.time_s,
            [
                Series(f"gyro {a}", block.gyro_dps[:, i], c)
                for i, (a, c) in enumerate(zip("xyz", (X, Y, Z)))
            ],
            "Gyroscope",
            "°/s",
        ),
        line_chart(
            t,
            [
                Series(n, euler[:, i], c)
                for i, (n, c) in enumerate(zip(("roll", "pitch", "yaw"), (X, Y, Z)))
            ],
            "Attitude (Euler ZYX, yaw counter-clockwise from east)",
            "°",
        ),
        line_chart(
            t,
            [Series(n, results.vel_mps[:, i], c) for i, (n, c) in enumerate(zip("ENU", (X, Y, Z)))],
            "Velocity",
            "m/s",
        ),
        line_chart(
            t,
            [Series(n, results.pos_m[:, i], c) for i, (n, c) in enumerate(zip("ENU", (X, Y, Z)))],
            "Position",
            "m",
        ),
    ]
    reference = None
    if has_reference_position(block):
        ref = aligned_reference_position(block.true_pos_m, results.pos_m)
        reference = (ref[:, 0], ref[:, 1], "reference", W)
    charts.insert(
        0,
        xy_chart(
            results.pos_m[:, 0],
            results.pos_m[:, 1],
            "Trajectory seen from above (north up)",
            other=reference,
        ),
    )
    if has_reference_attitude(block):
        errors = attitude_errors_deg(results.quat, block.true_quat)
        charts.append(
            line_chart(
                t,
                [
                    Series("total", errors["total"], W),
                    Series("heading", errors["heading"], Z),
                    Series("inclination", errors["inclination"], X),
                ],
                "Attitude error against the reference",
                "°",
            )
        )
    name = escape(str(getattr(path, "name", path)))
    made = datetime.now(timezone.utc).isoformat(timespec="seconds")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>imuscope report: {name}</title><style>{STYLE}</style></head><body>",
        f"<h1>{name}</h1>",
        f'<p class="note">imuscope {escape(__version__)} · {escape(made)} · {escape(processing)}</p>',
        _warnings_list(warnings),
        "<h2>What the log holds</h2>",
        _facts_table(facts),
        "<h2>Trajectory</h2>",
        f"<p>{escape(describe_trajectory(trajectory))}; it rose {trajectory.rise_m:.3g} m.</p>",
        *charts,
    ]
    sd = results.diagnostics.get("pos_sd_m") if results.diagnostics else None
    if sd is not None and len(sd) == len(
        t
    ):  # the INS's own figure of how far to trust the position
        sd = 2.0 * np.asarray(sd, dtype=float)
        parts.append(
            line_chart(
                t,
                [Series(f"2σ {n}", sd[:, i], c) for i, (n, c) in enumerate(zip("ENU", (X, Y, Z)))],
                "Position uncertainty (2σ, the filter's own)",
                "m",
            )
        )
    if mounting:
        parts[parts.index("<h2>Trajectory</h2>") : parts.index("<h2>Trajectory</h2>")] = (
            _mounting_section(mounting)
        )
    gait = walk_gait(block, results)
    if gait is not None:  # a foot-mounted walk: its strides from the dead-reckoned positions
        parts += ["<h2>Gait</h2>", f"<p>{escape(describe_gait(gait))}.</p>"]
    segments = marker_segments(log_markers(block, path)[0], results)
    if segments:
        parts += ["<h2>Between the markers</h2>", _segments_table(segments)]
    if engine is not None and engine.parameters:
        parts += [
            f"<h2>Parameters of {escape(engine.name)}</h2>",
            '<p class="note">Bold: set away from its default.</p>',
            _parameters_table(engine),
        ]
    if scores:
        parts += [
            "<h2>Every engine on this log</h2>",
            '<p class="note">Offline, with the log\'s calibration; bold: the best of an error column '
            "against the reference (hover a figure for what it is).</p>",
            _scores_table(scores),
        ]
    parts += ["<h2>Header as written</h2>", _header_table(facts["header"]), "</body></html>"]
    return "\n".join(parts) + "\n"
