"""Run benchmarks and write what each printed into ``docs/benchmarks/NAME.md``, so the figures in the
docs are the scripts' own output, not copied by hand.

    .venv/bin/python benchmarks/write_docs.py                    # every benchmark below
    .venv/bin/python benchmarks/write_docs.py bench_batch bench_udp

Each page records the command, when and where it ran (the commit, the processor, its cores, the
load on the machine before the run: a shared machine's figures say so), how long it took, and the
script's output as printed. A script that fails gets a page saying so, with its exit status and
its last lines of stderr; the others still run. The GUI benchmarks run under ``xvfb-run`` when
there is no display.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "benchmarks"

# name: (arguments, needs a display, what it measures)
BENCHMARKS = {
    "bench_speed": (
        [],
        False,
        "process per engine on a one-hour log: engine, pipeline, CSV; bare vqf and imufusion",
    ),
    "bench_orientation_broad": (
        [],
        False,
        "attitude RMSE on the shared BROAD trials against vqf, imufusion, ahrs",
    ),
    "bench_tuning_cv": (
        [],
        False,
        "leave-one-out cross-validation of the engines' tuned value on BROAD",
    ),
    "bench_dead_reckoning": (
        [],
        False,
        "loop closure, BROAD trial 14, PyShoe trials, drift at rest",
    ),
    "bench_ins_cv": (
        [],
        False,
        "leave-one-out cross-validation of the INS auto preset's SHOE threshold rule on PyShoe",
    ),
    "bench_hand_rests": (
        [],
        False,
        "hand-held logs with rests: the INS auto path on BROAD's trials with breaks, "
        "leave-one-out, uncertainty per phase, peers",
    ),
    "bench_ins_classifier": (
        [],
        False,
        "the auto preset's mounting classifier on every shared recording: confusion "
        "table, leave-one-out",
    ),
    "bench_batch": (
        [],
        False,
        "score of 16 logs on one core, two cores and a two-worker Dask cluster",
    ),
    "bench_csv": ([], False, "the results CSV's formatters against numpy.savetxt and others"),
    "bench_logs": ([], False, "log reading and writing speed, streamed memory"),
    "bench_udp": ([], False, "the live UDP output's cost against json.dumps"),
    "bench_usb_decode": (
        [],
        False,
        "the 1056 packet decoder's throughput, live CPU share, hidapi path against pyusb path",
    ),
    "soak_hid_recording": (
        [],
        False,
        "a 30-minute recording through the fake hid 1056 in simulated time: no report lost",
    ),
    "bench_gui": ([], True, "the real window: frame rate, CPU share, sample-to-screen delay"),
    "bench_long_log": ([], True, "an hour-long log in the real window: load, memory, seek"),
}

XVFB_SERVER_ARGS = "-screen 0 1600x1000x24 +extension GLX +render -noreset"


def machine_line() -> str:
    model = "unknown processor"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}; load average before the run {load}"


def commit() -> str:
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        return f"{head}{' (with uncommitted changes)' if dirty else ''}" if head else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def command_for(name: str, arguments: list[str], needs_display: bool) -> list[str]:
    command = [sys.executable, str(ROOT / "benchmarks" / f"{name}.py"), *arguments]
    if needs_display and not os.environ.get("DISPLAY") and shutil.which("xvfb-run"):
        command = ["xvfb-run", "-a", "-s", XVFB_SERVER_ARGS, *command]
    return command


def run_one(name: str) -> Path:
    arguments, needs_display, about = BENCHMARKS[name]
    command = command_for(name, arguments, needs_display)
    machine, started_at = machine_line(), dt.datetime.now(dt.timezone.utc)
    started = time.perf_counter()
    result = subprocess.run(
        command,
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    elapsed = time.perf_counter() - started
    shown = " ".join(["python", f"benchmarks/{name}.py", *arguments])
    lines = [
        f"# `{name}`: {about}",
        "",
        "Written by `benchmarks/write_docs.py` from the script's own output; do not edit by hand.",
        "",
        f"- command: `{shown}`",
        f"- ran: {started_at:%Y-%m-%d %H:%M} UTC, {elapsed:.0f} s, commit {commit()}",
        f"- machine: {machine}",
        "",
    ]
    if result.returncode == 0:
        lines += ["```", result.stdout.rstrip(), "```", ""]
    else:
        tail = "\n".join(result.stderr.strip().splitlines()[-15:])
        lines += [
            f"**The run failed** (exit status {result.returncode}); its last lines:",
            "",
            "```",
            tail,
            "```",
            "",
        ]
    DOCS.mkdir(parents=True, exist_ok=True)
    page = DOCS / f"{name}.md"
    page.write_text("\n".join(lines), encoding="utf-8")
    return page


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "names", nargs="*", help=f"benchmarks to run (default: all): {', '.join(BENCHMARKS)}"
    )
    names = parser.parse_args().names or list(BENCHMARKS)
    unknown = [name for name in names if name not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark {', '.join(unknown)}; known: {', '.join(BENCHMARKS)}")
    for name in names:
        page = run_one(name)
        print(f"{page.relative_to(ROOT)} written", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
