"""``imuscope report IN|FOLDER --out REPORT.html|FOLDER [--engine NAME] [--no-zupt] [--zupt-preset P] [--no-scores]
[--start-s S] [--stop-s S]``: the log as one self-contained HTML page (``imuscope.core.analysis.report``): what it
holds, its trajectory and charts, every engine's scores, its header. Processed offline, as the
window processes a loaded log, with the calibration its header carries. A folder of logs gives
one page a log, ``NAME-report.html`` in the same subfolder of ``--out``, on every core
(``--jobs``)."""

from __future__ import annotations

import sys
from pathlib import Path

from imuscope.app.commands.process import header_profile
from imuscope.core.files.outputs import replace_when_complete
from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log


def run(args) -> int:
    from imuscope.core.logs.exports import folder_is_export

    if Path(args.input).is_dir() and not folder_is_export(
        args.input
    ):  # an export folder is one recording
        return _run_folder(args)
    return _run_one(args)


def report_name(log_name: str) -> str:
    """``walk.csv`` → ``walk-report.html``."""
    from imuscope.app.commands.process import tagged_name

    return tagged_name(log_name, "report")[: -len(".csv")] + ".html"


def report_log_task(args) -> tuple[int, str, str]:
    """One log of a folder's run (:func:`imuscope.core.batch.run_batch`): (exit status, stdout, stderr)."""
    from imuscope.app.commands.folder_run import captured_run

    return captured_run(_run_one, args)


def _run_folder(args) -> int:
    from imuscope.app.commands.folder_run import run_folder

    return run_folder(args, "report", report_log_task, report_name, "reported")


def _run_one(args) -> int:
    from imuscope.core.fusion import ENGINES, get_engine
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.analysis.report import log_report
    from imuscope.core.analysis.scoring import score_engines

    try:
        engine = get_engine(args.engine or "default-offline", offline=True)
        reader = open_log(args.input)
        block = reader.read_all()
    except (ValueError, LogFormatError) as exc:
        print(f"imuscope report: {exc}", file=sys.stderr)
        return 2
    if len(block) and (args.start_s is not None or args.stop_s is not None):
        block = block.slice_time(args.start_s, args.stop_s)
    if len(block) < 2 or not (block.has_sensor("gyro") and block.has_sensor("acc")):
        print(
            f"imuscope report: {args.input}: needs gyroscope and accelerometer samples",
            file=sys.stderr,
        )
        return 2
    for warning in getattr(reader, "warnings", ()):
        print(f"imuscope report: warning: {warning}", file=sys.stderr)
    profile = header_profile(reader, args.zupt_preset)
    profile = profile or None
    from imuscope.core.motion.auto_choice import log_engine_spec, mounting_of
    from imuscope.core.motion.zupt import requested_detector

    spec = (
        args.engine
        or log_engine_spec(None, requested_detector(profile), not args.no_zupt, True)
        or engine.spec
    )
    engine = get_engine(spec, profile=profile, offline=True)
    results = process_block(
        block, engine=engine, offline=True, zupt=not args.no_zupt, profile=profile
    )
    mounting = mounting_of(engine)
    zupt = "no ZUPT" if args.no_zupt else f"ZUPT ({args.zupt_preset or 'the profile'}'s detector)"
    if mounting is not None and not args.zupt_preset:
        zupt = (
            "ZUPT (the detector chosen for the log)"
            if requested_detector(profile) is None
            else zupt
        )
    processing = f"engine {engine.spec}, offline, {zupt}"
    if args.start_s is not None or args.stop_s is not None:
        start = "the start" if args.start_s is None else f"{args.start_s:g} s"
        stop = "the end" if args.stop_s is None else f"{args.stop_s:g} s"
        processing += f", from {start} to {stop}"
    scores = (
        None
        if args.no_scores
        else score_engines(block, list(ENGINES), profile, offline=True, zupt=not args.no_zupt)
    )
    page = log_report(
        Path(args.input),
        block,
        getattr(reader, "header", {}) or {},
        results,
        getattr(reader, "format", None),
        processing,
        scores,
        engine=engine,
        mounting=mounting,
        read_warnings=getattr(reader, "warnings", ()),
    )
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        replace_when_complete(out, lambda partial: partial.write_text(page, encoding="utf-8"))
    except OSError as exc:
        print(f"imuscope report: {out}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"{out}: report of {args.input} ({len(page) / 1e3:.0f} kB)", file=sys.stderr)
    return 0
