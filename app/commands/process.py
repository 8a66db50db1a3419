"""``imuscope process IN --out OUT.csv [--engine NAME] [--no-zupt] [--offline|--causal] [--json] [--start-s S] [--stop-s S]``.

A log is processed offline (smoothed over the whole log) by default, as the app's replay does;
``--causal`` asks for the live-equivalent run (what a device would have shown), ``--offline`` is
still accepted. The ``--json`` summary says which ran in ``"offline"``.

IN may be a folder: every log in it (subfolders too) is processed into the folder ``--out``, as
``NAME-results.csv`` in the same subfolder, one ``--json`` summary a line.

Reads any supported log (``imuscope.core.logs.open_log``), applies the calibration/profile found in its
header (keys ``calibration`` and/or ``profile``, in the layouts ``imuscope.core.calibration.apply`` reads:
``compass``, ``gyro_offsets_dps``/``gyro``, latency, ``zupt``), runs ``imuscope.core.motion.pipeline.process_block`` and writes
the results CSV: interfaces.md's fixed columns first, then the diagnostics
(``gyro_bias_x_dps``…, ``mag_disturbed``, ``acc_rejected``, ``rest_detected``, ``gyro_bridged``,
``acc_bridged``). Bad input → exit 2 with ``imuscope process: FILE[:LINE]: problem``.

What the USB driver records under ``calibration`` — ``host`` (corrections it applied on the host)
and ``factory`` (the unit's conversion constants) — is already in the samples and is not applied
again; neither is the simulator's ``simulator`` entry (its error model, i.e. ground truth).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from imuscope.core.motion.auto_choice import describe_mounting
from imuscope.core.errors import LogFormatError
from imuscope.core.calibration.apply import profile_from_header
from imuscope.core.logs.results_csv import ResultsCsvWriter
from imuscope.core.motion.gait import (
    Strides,
    advise_foot_preset,
    describe_gait,
    log_strides,
    summarise_gait,
    write_strides_csv,
)
from imuscope.core.files.jsonio import json_safe
from imuscope.core.logs.markers import log_markers, marker_segments
from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory
from imuscope.core.motion.zupt import ZuptParams, with_zupt_preset, zupt_preset


def header_profile(reader, zupt_preset: str | None = None) -> dict:
    """The calibration and profile the log's header asks processing to apply ({} for none),
    with the stationary detector of ``zupt_preset`` ("hand", "foot") in place of its own when given."""
    profile = (
        profile_from_header(
            getattr(reader, "header", {}) or {}, source=getattr(reader, "path", None)
        )
        or {}
    )
    return with_zupt_preset(profile, zupt_preset) if zupt_preset else profile


LOG_SUFFIXES = (
    ".csv.gz",
    ".csv",
    ".mat",
    ".hdf5",
    ".h5",
    ".npz",
    ".zip",
    ".bag",
    ".db3",
    ".mcap",
    ".txt",
)


def tagged_name(name: str, tag: str) -> str:
    """``walk.csv`` (or any log suffix) → ``walk-TAG.csv``."""
    for suffix in LOG_SUFFIXES:
        if name.lower().endswith(suffix):
            name = name[: -len(suffix)]
            break
    return f"{name}-{tag}.csv"


def results_name(log_name: str) -> str:
    """``walk.csv`` → ``walk-results.csv``: a log's results file in a folder's run."""
    return tagged_name(log_name, "results")


def run(args) -> int:
    from imuscope.core.logs.exports import folder_is_export

    if Path(args.input).is_dir() and not folder_is_export(
        args.input
    ):  # an export folder is one recording
        return _run_folder(args)
    return _run_one(args)


def _run_folder(args) -> int:
    """Every log in the folder ``args.input`` (subfolders too), each to ``args.out``/same
    subfolder/NAME-results.csv, on every core; with --json one summary a line. The worst exit status."""
    from imuscope.app.commands.folder_run import run_folder

    return run_folder(args, "process", process_log_task, results_name, "processed")


def process_log_task(args) -> tuple[int, str, str]:
    """One log of a folder's run, a task of :func:`imuscope.core.batch.run_batch`: (exit status, stdout,
    stderr). The results CSV is written by the task itself: the parent never holds a log's rows."""
    from imuscope.app.commands.folder_run import captured_run

    return captured_run(_run_one, args)


def strides_name(out) -> Path:
    """``walk-results.csv`` (or ``.csv.gz``) → ``walk-results-strides.csv`` beside it."""
    out = Path(out)
    return out.with_name(tagged_name(out.name, "strides"))


def segment_record(first, second, summary) -> dict:
    """A stretch between two markers, for ``--json``."""
    return {
        "from": first.number,
        "to": second.number,
        "from_note": first.note,
        "to_note": second.note,
        "start_s": first.time_s,
        "stop_s": second.time_s,
        "trajectory": summary.as_dict(),
    }


def segment_line(first, second, summary) -> str:
    notes = f" ({first.note or '–'} → {second.note or '–'})" if first.note or second.note else ""
    return (
        f"  markers {first.number}→{second.number}{notes}, {first.time_s:.3f}–{second.time_s:.3f} s: "
        f"{describe_trajectory(summary)}"
    )


LEVELLED_HORIZONTAL_MPS2 = (
    1e-9  # RMS horizontal linear acceleration below this: none at all (rounding only)
)


def levelled_on_the_accelerometer(results) -> str | None:
    """A warning when the linear acceleration has no horizontal part at all while it has a
    vertical one: the engine levels every sample on the accelerometer itself (``seed-compass``:
    tilt from each sample's own specific force), so whatever the device did, the specific force
    rotated into the world is vertical and the position can only move up and down."""
    lin = np.asarray(results.lin_acc_mps2, dtype=float)
    lin = lin[np.all(np.isfinite(lin), axis=1)]
    if len(lin) < 2:
        return None
    horizontal = float(np.sqrt(np.mean(np.sum(lin[:, :2] ** 2, axis=1))))
    vertical = float(np.sqrt(np.mean(lin[:, 2] ** 2)))
    if horizontal < LEVELLED_HORIZONTAL_MPS2 and vertical > 1e3 * LEVELLED_HORIZONTAL_MPS2:
        return (
            "the engine's attitude is levelled on each accelerometer sample itself, so the linear acceleration "
            'has no horizontal part: the position moves only up and down ("on ground" is 0 by construction); '
            "use an engine that fuses the gyroscope for a trajectory"
        )
    return None


def _run_one(args) -> int:
    from imuscope.core.fusion import get_engine
    from imuscope.core.logs import open_log
    from imuscope.core.motion.pipeline import stream_block

    started = time.perf_counter()
    try:
        engine = get_engine(args.engine, offline=args.offline) if args.engine else None
    except ValueError as exc:
        print(f"imuscope process: {exc}", file=sys.stderr)
        return 2
    try:
        reader = open_log(args.input, column_map=getattr(args, "map", None))
        block = reader.read_all()
    except LogFormatError as exc:
        print(f"imuscope process: {exc}", file=sys.stderr)
        return 2
    if len(block) and (args.start_s is not None or args.stop_s is not None):
        block = block.slice_time(args.start_s, args.stop_s)
        if len(block) == 0:
            print(
                f"imuscope process: {args.input}: no samples from {args.start_s} s to {args.stop_s} s",
                file=sys.stderr,
            )
            return 2
    if len(block) == 0:
        print(f"imuscope process: {args.input}: no samples", file=sys.stderr)
        return 2
    if not (block.has_sensor("gyro") and block.has_sensor("acc")):
        print(
            f"imuscope process: {args.input}: needs gyroscope and accelerometer columns",
            file=sys.stderr,
        )
        return 2
    if (getattr(reader, "header", None) or {}).get("acc_gravity_removed"):
        print(
            f"imuscope process: {args.input}: the accelerometer has gravity removed (a linear/user "
            f"acceleration); processing needs the reading with gravity — see imuscope info",
            file=sys.stderr,
        )
        return 2
    try:
        profile = header_profile(reader)  # a damaged calibration in the header: refused, naming it
    except LogFormatError as exc:
        print(f"imuscope process: {exc}", file=sys.stderr)
        return 2
    if getattr(args, "profile", None):
        from imuscope.core.files.jsonio import load_json_file
        from imuscope.core.files.schema import calibration_schema, check_file

        try:
            profile["profile"] = check_file(
                calibration_schema(), load_json_file(args.profile), args.profile
            )
        except LogFormatError as exc:
            print(f"imuscope process: {exc}", file=sys.stderr)
            return 2
    if getattr(args, "zupt_preset", None):
        profile = with_zupt_preset(profile, args.zupt_preset)
    profile = profile or None
    # no engine named: the auto default (imuscope.core.motion.auto_choice), the same as the window's on this log
    from imuscope.core.motion.auto_choice import log_engine_spec
    from imuscope.core.motion.zupt import requested_detector

    spec = (
        engine.spec
        if engine
        else log_engine_spec(None, requested_detector(profile), not args.no_zupt, args.offline)
    )
    engine = get_engine(spec, profile=profile, offline=args.offline)
    try:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        # the file is written on another core while the pipeline computes the next rows
        with ResultsCsvWriter(args.out, keep_rows=len(block)) as writer:
            stream_block(
                block,
                writer.put,
                engine=engine,
                offline=args.offline,
                zupt=not args.no_zupt,
                profile=profile,
            )
    except OSError as exc:
        print(f"imuscope process: {args.out}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    results, rows = writer.results, writer.rows
    strides = log_strides(block)  # for the foot-preset hint and the gait alike
    # the INS chooses its detector itself: no advice to give
    reason = (
        None
        if args.no_zupt or engine.name == "ins"
        else advise_foot_preset(block, profile, strides)
    )
    hint = (
        f"{reason}; try the default (no --engine, no --zupt-preset: the INS with a detector chosen for the "
        "log) or --zupt-preset foot"
        if reason
        else None
    )
    elapsed = time.perf_counter() - started
    trajectory = summarise_trajectory(results.time_s, results.pos_m, results.vel_mps)
    markers, markers_problem = log_markers(block, args.input)
    segments = marker_segments(markers, results)
    gait = summarise_gait(strides, results.time_s, results.pos_m) if strides.is_gait else None
    strides_file = None
    if getattr(args, "strides", False):  # a log that is not a walk gets the header alone
        strides_file = strides_name(args.out)
        try:
            write_strides_csv(
                strides_file, strides if gait else Strides.none(), results.time_s, results.pos_m
            )
        except OSError as exc:
            print(
                f"imuscope process: {strides_file}: cannot write: {exc.strerror or exc}",
                file=sys.stderr,
            )
            return 2
    summary = {
        "input": os.fspath(args.input),
        "format": getattr(reader, "format", None),
        "output": os.fspath(args.out),
        "engine": engine.spec,
        "engine_parameters": engine.parameter_values(),
        "offline": bool(args.offline),
        "zupt": not args.no_zupt,
        "zupt_preset": zupt_preset(profile),
        "zupt_thresholds": ZuptParams.from_profile(profile).to_dict(),
        "hint": hint,
        "rows": rows,
        "profile_applied": bool(profile) and any(k in profile for k in ("profile", "calibration")),
        "final_position_m": results.pos_m[-1].tolist(),
        "stationary_fraction": float(np.mean(results.stationary)),
        "seconds": elapsed,
        "trajectory": trajectory.as_dict(),
        "marker_segments": [segment_record(*segment) for segment in segments],
        "gait": None if gait is None else gait.as_dict(),
        "strides_file": None if strides_file is None else os.fspath(strides_file),
    }
    from imuscope.core.logs.checks import trajectory_warnings

    # likely unit mistakes seen on reading, a trajectory no motion can make, a markers file's problem
    choice = engine.choice_summary() if callable(getattr(engine, "choice_summary", None)) else None
    if choice is not None:  # what the INS took the log for, and the detector it chose
        summary["mounting"] = {**choice["mounting"], "description": describe_mounting(choice)}
        if choice["mounting"].get("detector") and not choice["mounting"].get("fallback"):
            summary["zupt_preset"] = choice["mounting"]["detector"]
    warnings = [
        *getattr(reader, "warnings", []),
        *(choice["warnings"] if choice else []),
        *trajectory_warnings(summary["trajectory"]),
        *(w for w in (markers_problem, levelled_on_the_accelerometer(results)) if w),
    ]
    summary["warnings"] = warnings
    for warning in warnings:
        print(f"imuscope process: warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(json_safe(summary), allow_nan=False))
    else:
        ran = (
            f"{engine.spec} → smooth"
            if choice is not None and choice["mounting"].get("fallback")
            else engine.spec
        )
        print(
            f"{args.out}: {rows} rows, engine {ran} ({'offline' if args.offline else 'causal'}), "
            f"{'no ' if args.no_zupt else ''}ZUPT, {elapsed:.2f} s; {describe_trajectory(trajectory)}",
            file=sys.stderr,
        )
        if choice is not None:
            print(f"  detector: {describe_mounting(choice)}", file=sys.stderr)
        if gait is not None:
            print(f"  gait: {describe_gait(gait)}", file=sys.stderr)
        for segment in segments:
            print(segment_line(*segment), file=sys.stderr)
    if hint:
        print(f"imuscope process: hint: {args.input}: {hint}", file=sys.stderr)
    return 0
