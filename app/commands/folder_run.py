"""A command run over a folder of logs (``process FOLDER``, ``report FOLDER``): one task a log,
on every core (imuscope.core.batch), each log's output file in the same subfolder of ``--out``, and each
log's messages printed in the folder's order, whichever finished first."""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
from collections.abc import Callable
from pathlib import Path


def captured_run(
    run_one: Callable[[argparse.Namespace], int], args: argparse.Namespace
) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``run_one(args)``: what a worker sends back for the
    parent to print in order."""
    printed, told = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(told):
        status = run_one(args)
    return status, printed.getvalue(), told.getvalue()


def run_folder(
    args: argparse.Namespace,
    command: str,
    task: Callable,
    output_name: Callable[[str], str],
    done_word: str,
) -> int:
    """``task`` (a module-level function of one Namespace returning :func:`captured_run`'s
    triple) for every log under the folder ``args.input``, its ``out`` being
    ``args.out``/same subfolder/``output_name(log name)``. Prints "N of M logs DONE_WORD into
    OUT" and returns the worst exit status."""
    from imuscope.core.batch import BatchProgress, default_jobs, run_batch
    from imuscope.core.files.outputs import input_written_by
    from imuscope.core.errors import LogFormatError
    from imuscope.core.logs.column_map import load_column_map
    from imuscope.core.logs.folders import scan_folder

    folder, out_dir = Path(args.input), Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        print(
            f"imuscope {command}: {out_dir}: for a folder of logs, --out names a folder",
            file=sys.stderr,
        )
        return 2
    try:
        column_map = load_column_map(args.map) if getattr(args, "map", None) else None
    except LogFormatError as exc:
        print(f"imuscope {command}: {exc}", file=sys.stderr)
        return 2
    logs, skipped, stopped_early = scan_folder(
        folder, column_map=column_map
    )  # an export folder: one log
    # files written into the folder itself (an earlier run's) are not logs to process
    logs = [log for log in logs if not Path(log).resolve().is_relative_to(out_dir.resolve())]
    for name, reason in skipped:  # every file left out, named with why
        print(f"imuscope {command}: skipped {name}: {reason}", file=sys.stderr)
    if not logs:
        print(
            f"imuscope {command}: {folder}: no log in this folder ({len(skipped)} files skipped)",
            file=sys.stderr,
        )
        return 2
    tasks = []
    for log in logs:
        relative = Path(log).relative_to(folder)
        out = out_dir / relative.parent / output_name(relative.name)
        if input_written_by(out, [log]):  # a results name that is a link to the log itself
            print(
                f"imuscope {command}: {out}: is the log {log} itself (a link); not written",
                file=sys.stderr,
            )
            return 2
        tasks.append(argparse.Namespace(**{**vars(args), "input": log, "out": str(out)}))
    statuses = []
    jobs = default_jobs() if getattr(args, "jobs", None) is None else args.jobs
    try:
        for done in run_batch(
            task,
            tasks,
            jobs=jobs,
            cluster=getattr(args, "cluster", None),
            on_done=BatchProgress(f"imuscope {command}", sys.stderr),
        ):
            status, printed, told = done.value or (
                2,
                "",
                f"imuscope {command}: {done.item.input}: {done.error}\n",
            )
            sys.stdout.write(printed)
            sys.stderr.write(told)
            statuses.append(status)
    except RuntimeError as exc:  # the cluster cannot be reached, or its client is not installed
        print(f"imuscope {command}: {exc}", file=sys.stderr)
        return 2
    failed = sum(status != 0 for status in statuses)
    more = " (the folder holds more: only the first ones were looked at)" if stopped_early else ""
    print(
        f"imuscope {command}: {len(logs) - failed} of {len(logs)} logs {done_word} into {out_dir}{more}",
        file=sys.stderr,
    )
    return max(statuses)
