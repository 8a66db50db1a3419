"""``imuscope score IN… [--engines SPEC,…|all] [--sweep NAME=V1,V2…] [--offline] [--no-zupt] [--zupt-preset P] [--json] [--csv OUT]
[--start-s S] [--stop-s S]``.

Runs every engine named on every log given (a folder: the logs in it) and prints one table per
log: attitude RMSE against the log's reference (total, heading, inclination, as BROAD scores),
the position error against its reference position, where the trajectory ended against its start,
and the speed. With several logs, a last table gives each engine's mean over the logs that have
a reference. A log that cannot be read is named with its problem and the others go on (exit 2 at
the end); nothing to score at all is exit 2 as well.

An engine may come with parameters (``vqf:tauMag=15,tauAcc=2``, see ``imuscope engines NAME``), and
``--sweep tauMag=5,10,20`` scores each engine named once per value (several sweeps: every
combination), to find the setting that suits the logs; each row names its spec.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from imuscope.app.commands.process import header_profile
from imuscope.core.batch import BatchProgress, default_jobs, run_batch
from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import json_safe
from imuscope.core.logs import open_log
from imuscope.core.logs.folders import scan_folder
from imuscope.core.files.safe_text import csv_text_cell
from imuscope.core.analysis.scoring import (
    SCORE_COLUMNS,
    EngineScore,
    engine_specs,
    figure_text,
    mean_scores,
    score_engines,
)
from imuscope.core.analysis.truth import reference_names
from imuscope.core.motion.zupt import detector_sweep, is_detector_parameter

CSV_COLUMNS = (
    "log",
    "engine",
    "offline",
    "total_rmse_deg",
    "heading_rmse_deg",
    "inclination_rmse_deg",
    "position_rmse_m",
    "position_final_m",
    "path_m",
    "path_horizontal_m",
    "end_to_start_m",
    "end_to_start_horizontal_m",
    "samples_per_cpu_s",
    "detector",
)


def log_paths(inputs, column_map=None) -> tuple[list[str], list[str]]:
    """(logs, problems): the files given, and the logs in the folders given (with a column map:
    also the CSVs it fits)."""
    logs, problems = [], []
    for given in inputs:
        path = Path(given)
        if path.is_dir():
            found, skipped, _ = scan_folder(
                path, column_map=column_map
            )  # an export folder: itself, one recording
            for (
                name,
                reason,
            ) in skipped:  # named, not a failure: a dataset folder holds READMEs and licences
                print(f"imuscope score: {path}: skipped {name}: {reason}", file=sys.stderr)
            if not found:
                problems.append(f"{path}: no log in this folder ({len(skipped)} files skipped)")
            logs += found
        elif path.exists():
            logs.append(str(path))
        else:
            problems.append(f"{path}: no such file or folder")
    return logs, problems


def alignment_lines(scores) -> list[str]:
    """How the reference's frames were fitted, per engine (nothing when it was not aligned)."""
    lines = []
    for s in scores:
        a = s.alignment
        if a and "world_angle_deg" in a:
            lines.append(
                f"    {s.label}: reference aligned — world rotation {a['world_angle_deg']:.1f}°, "
                f"body-to-marker {a['body_angle_deg']:.1f}°{', reference conjugated' if a['reference_conjugated'] else ''}"
                f", residual {a['residual_deg']:.2f}°"
            )
        elif a and "position_yaw_deg" in a:
            lines.append(
                f"    {s.label}: reference position turned {a['position_yaw_deg']:.1f}° about the vertical"
            )
    return lines


def _engine_width(engines) -> int:
    """The engine column's width: 13, or more for long specs ("vqf:tauMag=15,tauAcc=2")."""
    return max([13, *(len(engine) + 2 for engine in engines)])


def score_table(scores: list[EngineScore]) -> list[str]:
    widths = [max(len(column.title) + 2, 9) for column in SCORE_COLUMNS]
    name = _engine_width(s.label for s in scores)
    lines = [
        f"  {'engine':<{name}}{'mode':<9}"
        + "".join(f"{c.title:>{w}}" for c, w in zip(SCORE_COLUMNS, widths))
    ]
    for s in scores:
        cells = "".join(
            f"{figure_text(c.value(s), c.digits):>{w}}" for c, w in zip(SCORE_COLUMNS, widths)
        )
        lines.append(f"  {s.label:<{name}}{'offline' if s.offline else 'online':<9}{cells}")
    levelled = [s.label for s in scores if only_vertical(s.trajectory)]
    if levelled:
        lines.append(
            f"  {', '.join(levelled)}: on ground 0 by construction: the attitude is levelled on each "
            f"accelerometer sample, so the linear acceleration has no horizontal part"
        )
    return lines


def only_vertical(trajectory) -> bool:
    """A trajectory that moved, but not at all on the ground plane (an engine levelled on the
    accelerometer sample by sample: seed-compass)."""
    return trajectory.end_to_start_horizontal_m < 1e-9 and trajectory.end_to_start_m > 1e-3


def mean_table(means: dict) -> list[str]:
    name = _engine_width(means)
    lines = [
        f"  {'engine':<{name}}{'logs':>5}{'total°':>8}{'heading°':>10}{'inclin.°':>10}{'pos RMSE m':>12}{'pos end m':>11}"
    ]
    for engine, m in means.items():
        lines.append(
            f"  {engine:<{name}}{m['total_rmse_deg_logs']:>5}{figure_text(m['total_rmse_deg'], 2):>8}"
            f"{figure_text(m['heading_rmse_deg'], 2):>10}{figure_text(m['inclination_rmse_deg'], 2):>10}"
            f"{figure_text(m['position_rmse_m'], 3):>12}{figure_text(m['position_final_m'], 3):>11}"
        )
    return lines


def _read(path: str, args):  # args: the command line's or a ScoreOptions
    """(block, profile, reference text, align, the reader's warnings) of one log; LogFormatError or
    ValueError say what is wrong."""
    reader = open_log(path, column_map=getattr(args, "map", None))
    block = reader.read_all()
    if len(block) and (args.start_s is not None or args.stop_s is not None):
        block = block.slice_time(args.start_s, args.stop_s)
    if not (len(block) and block.has_sensor("gyro") and block.has_sensor("acc")):
        raise ValueError(f"{path}: needs gyroscope and accelerometer samples")
    profile = header_profile(reader, args.zupt_preset)
    references = reference_names(block)
    # a reference in another frame (motion capture) is aligned unless --no-align
    align = (
        bool(references)
        and (getattr(reader, "header", None) or {}).get("reference_frame") == "other"
        and not getattr(args, "no_align", False)
    )
    about = (
        f"reference {' and '.join(references)}" if references else "no reference: trajectory only"
    )
    if align:
        about += ", aligned to each estimate (its frames fitted; --no-align to score it as it is)"
    return (
        block,
        profile or None,
        f"{block.duration_s:.1f} s, {len(block):,} samples, {about}",
        align,
        list(getattr(reader, "warnings", [])),
    )


@dataclass(frozen=True)
class ScoreOptions:
    """What every log of one ``imuscope score`` is scored with (sent to each worker)."""

    engines: tuple[str, ...]
    detectors: tuple[str | None, ...]
    offline: bool
    no_zupt: bool
    zupt_preset: str | None
    start_s: float | None
    stop_s: float | None
    map: str | None = None  # a column map's path (imuscope.core.logs.column_map)
    no_align: bool = False  # score a reference in another frame as it is


def score_log(task: tuple[str, ScoreOptions]) -> dict:
    """One log's scores, a task of :func:`imuscope.core.batch.run_batch`: ``{"problem": text}`` for a log
    that cannot be scored, else its ``about`` line, ``scores`` and the ``--json`` record."""
    path, options = task
    try:
        block, profile, about, align, warnings = _read(path, options)
    except (LogFormatError, ValueError) as exc:
        return {"problem": str(exc)}
    scores = score_engines(
        block,
        list(options.engines),
        profile,
        offline=options.offline,
        zupt=not options.no_zupt,
        detectors=list(options.detectors),
        align=align,
    )
    return {
        "about": about,
        "scores": scores,
        "warnings": warnings,
        "record": {
            "log": path,
            "duration_s": block.duration_s,
            "samples": len(block),
            "scores": [s.as_dict() for s in scores],
        },
    }


def run(args) -> int:
    try:
        sweeps = args.sweep or []
        detector_sweeps = [
            sweep for sweep in sweeps if is_detector_parameter(sweep.partition("=")[0].strip())
        ]
        engine_sweeps = [sweep for sweep in sweeps if sweep not in detector_sweeps]
        engines = engine_specs(args.engines, engine_sweeps, offline=args.offline)
        detectors = detector_sweep(args.zupt_preset, detector_sweeps)
    except ValueError as exc:
        print(f"imuscope score: {exc}", file=sys.stderr)
        return 2
    try:
        from imuscope.core.logs.column_map import load_column_map

        column_map = load_column_map(args.map) if getattr(args, "map", None) else None
    except LogFormatError as exc:
        print(f"imuscope score: {exc}", file=sys.stderr)
        return 2
    paths, problems = log_paths(args.inputs, column_map)
    options = ScoreOptions(
        tuple(engines),
        tuple(detectors),
        bool(args.offline),
        bool(args.no_zupt),
        args.zupt_preset,
        args.start_s,
        args.stop_s,
        getattr(args, "map", None),
        bool(getattr(args, "no_align", False)),
    )
    per_log, records = [], []
    jobs = default_jobs() if getattr(args, "jobs", None) is None else args.jobs
    progress = BatchProgress("imuscope score", sys.stderr)
    try:
        for task in run_batch(
            score_log,
            [(path, options) for path in paths],
            jobs=jobs,
            cluster=getattr(args, "cluster", None),
            on_done=progress,
        ):
            outcome = task.value or {"problem": f"{task.item[0]}: {task.error}"}
            if "problem" in outcome:
                problems.append(outcome["problem"])
                continue
            for warning in outcome.get(
                "warnings", ()
            ):  # readings treated as missing, a read stopped at the cap…
                print(f"imuscope score: warning: {warning}", file=sys.stderr)
            per_log.append(outcome["scores"])
            records.append(outcome["record"])
            if not args.json:
                print(
                    f"{task.item[0]} ({outcome['about']})",
                    *score_table(outcome["scores"]),
                    sep="\n",
                )
                for line in alignment_lines(outcome["scores"]):
                    print(line)
    except RuntimeError as exc:  # the cluster cannot be reached, or its client is not installed
        print(f"imuscope score: {exc}", file=sys.stderr)
        return 2
    for problem in problems:
        print(f"imuscope score: {problem}", file=sys.stderr)
    if not per_log:
        print("imuscope score: nothing to score", file=sys.stderr)
        return 2
    means = mean_scores(per_log) if len(per_log) > 1 else None
    if args.json:
        report = {"logs": records, "mean": means, "problems": problems}
        print(json.dumps(json_safe(report), allow_nan=False))  # a figure without a reference: null
    else:
        if means:
            print(
                f"mean over the {len(per_log)} logs (each figure over the logs that have its reference)",
                *mean_table(means),
                sep="\n",
            )
        for line in lowest_lines(means, per_log[0]):
            print(line)
    if args.csv:
        _write_csv(args.csv, records)
    return 2 if problems else 0


LOWEST = (
    ("total_rmse_deg", "total RMSE", "°", 2),
    ("position_final_m", "final position error", " m", 3),
)


def lowest_lines(means: dict | None, scores: list[EngineScore]) -> list[str]:
    """ "lowest total RMSE: tuned (2.19°)" for each error figure that tells the rows apart (the
    answer a sweep or a comparison is run for): over the means with several logs."""
    lines = []
    for key, what, unit, digits in LOWEST:
        values = (
            {label: m[key] for label, m in means.items()}
            if means
            else {s.label: getattr(s, key) for s in scores}
        )
        values = {label: value for label, value in values.items() if math.isfinite(value)}
        if len(values) > 1 and len({round(v, digits + 2) for v in values.values()}) > 1:
            best = min(values, key=values.get)
            lines.append(
                f"lowest {'mean ' if means else ''}{what}: {best} ({values[best]:.{digits}f}{unit})"
            )
    return lines


def _write_csv(out, records) -> None:
    """The rows into ``out``, put in place when complete (imuscope.core.files.outputs)."""
    from imuscope.core.files.outputs import replace_when_complete

    def write(path):
        with open(path, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(CSV_COLUMNS)
            for record in records:
                for s in record["scores"]:
                    flat = {
                        **s,
                        **{
                            k: s["trajectory"][k]
                            for k in (
                                "path_m",
                                "path_horizontal_m",
                                "end_to_start_m",
                                "end_to_start_horizontal_m",
                            )
                        },
                    }
                    writer.writerow(
                        [
                            _csv_value(str(record["log"])),
                            *(_csv_value(flat[c]) for c in CSV_COLUMNS[1:]),
                        ]
                    )

    replace_when_complete(out, write)


def _csv_value(value):
    """As the results CSV writes them: NaN as an empty cell, flags as 0/1; text (a log's name, an
    engine's spec) never read as a formula by a spreadsheet, numbers left numbers."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float) and not math.isfinite(value):
        return ""
    if isinstance(value, str):
        return csv_text_cell(value)
    return value
