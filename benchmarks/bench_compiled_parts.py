"""What a compiled part saves a user: ``imuscope process`` wall time on an hour-long log, with and without it.

A compiled part is kept only where it saves a user at least a second on an hour-long log
(issue 21), so this measures what the user waits for — the whole command, from start to the
results file written — not the kernel alone. It records a simulated hour at 250 Hz (or takes
``--log``), then runs ``imuscope process`` on it in fresh processes, round after round, in each
variant, the variants interleaved so that the shared machine's load falls on all of them alike:

- every checkout given with ``--tree LABEL=PATH`` (default: this one);
- in a checkout where C extensions (``core/_*.so``) are built: with all of them, with each one
  blocked in turn, and with none (a blocked extension is set to ``None`` in ``sys.modules``
  before the command runs, so its import fails as on a machine without a C compiler).

Prints each variant's median and best wall seconds and median CPU seconds (the process and its
threads), the seconds each compiled part saves per hour of log against the same checkout without
it, and whether every variant wrote the same bytes. On a shared machine the wall times spread
widely: quote the median and the best of several rounds, and the CPU seconds beside them.

    benchmarks/bench_compiled_parts.py --tree before=/tmp/before --tree after=. --rounds 3
    benchmarks/bench_compiled_parts.py --minutes 10 --modes causal --json
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE_RATE_HZ = 250.0  # the simulated recording's (a PhidgetSpatial 1056 at 4 ms)
MODES = {"offline": [], "causal": ["--causal"]}  # offline: what `process` does by default
# runs the command line with the named extensions made unimportable, as where they were never built
RUNNER = (
    "import sys\n"
    "for name in sys.argv[1].split(','):\n"
    "    if name: sys.modules[name] = None\n"
    "from imuscope.app.cli import main\n"
    "sys.exit(main(sys.argv[2:]))\n"
)


def built_extensions(tree: Path) -> list[str]:
    """The compiled modules built in ``tree``'s ``core/`` (``imuscope.core._csvkernel``…), sorted."""
    return sorted({f"core.{path.name.split('.')[0]}" for path in (tree / "core").glob("_*.so")})


def variants(trees: dict[str, Path]) -> list[tuple[str, Path, tuple[str, ...]]]:
    """(label, tree, blocked extensions): each tree with every subset of its extensions blocked."""
    found = []
    for label, tree in trees.items():
        built = built_extensions(tree)
        for count in range(len(built) + 1):
            for blocked in itertools.combinations(built, count):
                kept = [name.split(".")[1] for name in built if name not in blocked]
                name = f"{label}: " + (
                    " + ".join(kept) if kept else "no compiled part" if built else "numpy"
                )
                found.append((name, tree, blocked))
    return found


def run_process(
    tree: Path, blocked: tuple[str, ...], log: Path, out: Path, extra: list[str]
) -> tuple[float, float]:
    """(wall s, CPU s of the process and its children) of one ``imuscope process``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [
        sys.executable,
        "-c",
        RUNNER,
        ",".join(blocked),
        "process",
        str(log),
        "--out",
        str(out),
        *extra,
    ]
    began = time.perf_counter()
    child = subprocess.Popen(
        command, cwd=tree, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    _, status, usage = os.wait4(child.pid, 0)
    wall_s = time.perf_counter() - began
    child.returncode = os.waitstatus_to_exitcode(status)
    error = child.stderr.read().decode(errors="replace")
    child.stderr.close()
    if child.returncode:
        raise SystemExit(
            f"imuscope process failed in {tree} (blocked {blocked}): exit {child.returncode}\n{error}"
        )
    return wall_s, usage.ru_utime + usage.ru_stime


def digest(path: Path) -> str:
    sha = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def record_log(path: Path, minutes: float) -> None:
    """An hour (or ``minutes``) recorded as a user would, from the simulated 1056."""
    subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            str(path),
            "--seconds",
            str(minutes * 60),
            "--device",
            "sim://?scenario=mixed&seed=3",
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
    )


def log_hours(log: Path) -> float:
    """The log's length in hours, from its first to its last sample (one interval added)."""
    sys.path.insert(0, str(ROOT))
    from imuscope.core.logs import open_log

    time_s = open_log(log).read_all().time_s
    return (time_s[-1] - time_s[0] + 1.0 / SAMPLE_RATE_HZ) / 3600.0


def savings(rows: dict[str, dict], hours: float) -> list[dict]:
    """Per tree with extensions: the wall seconds per hour of log each one saves (the variant
    without it, the others kept, against all of them)."""
    saved = []
    for name, row in rows.items():
        if not row["blocked"] and row["built"]:
            for part in row["built"]:
                without = next(
                    r
                    for r in rows.values()
                    if r["tree"] == row["tree"]
                    and r["mode"] == row["mode"]
                    and r["blocked"] == [part]
                )
                saved.append(
                    {
                        "mode": row["mode"],
                        "tree": row["label"],
                        "part": part,
                        "saved_wall_s_per_hour": (without["wall_s"] - row["wall_s"]) / hours,
                        "saved_best_wall_s_per_hour": (without["best_wall_s"] - row["best_wall_s"])
                        / hours,
                        "saved_cpu_s_per_hour": (without["cpu_s"] - row["cpu_s"]) / hours,
                        "wall_ratio": without["wall_s"] / row["wall_s"],
                    }
                )
    return saved


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--tree",
        action="append",
        default=[],
        metavar="LABEL=PATH",
        help="a checkout to run `imuscope process` from (repeat; default: this one)",
    )
    parser.add_argument(
        "--log", type=Path, help="the log to process (default: a simulated recording)"
    )
    parser.add_argument(
        "--minutes", type=float, default=60.0, help="length of the simulated recording"
    )
    parser.add_argument(
        "--rounds", type=int, default=3, help="runs of each variant (the median is quoted)"
    )
    parser.add_argument(
        "--modes", default="offline,causal", help=f"comma-separated: {', '.join(MODES)}"
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    trees = (
        dict(entry.split("=", 1) for entry in args.tree) if args.tree else {"this tree": str(ROOT)}
    )
    trees = {label: Path(path).resolve() for label, path in trees.items()}
    modes = [mode for mode in args.modes.split(",") if mode]
    work = Path(tempfile.mkdtemp(prefix="imuscope-bench-compiled-"))
    log = args.log
    if log is None:
        log = work / "long.csv"
        record_log(log, args.minutes)
    out = work / "results.csv"

    found = variants(trees)
    times: dict[tuple[str, str], list[tuple[float, float]]] = {}
    digests: dict[tuple[str, str], set[str]] = {}
    for _ in range(args.rounds):
        for mode in modes:
            for name, tree, blocked in found:
                times.setdefault((mode, name), []).append(
                    run_process(tree, blocked, log, out, MODES[mode])
                )
                digests.setdefault((mode, name), set()).add(digest(out))
                out.unlink()
    hours = log_hours(log)
    rows = {}
    for mode in modes:
        for name, tree, blocked in found:
            runs = times[(mode, name)]
            rows[f"{mode} | {name}"] = {
                "mode": mode,
                "tree": str(tree),
                "label": name.split(":")[0],
                "built": built_extensions(tree),
                "blocked": list(blocked),
                "wall_s": statistics.median(w for w, _ in runs),
                "best_wall_s": min(w for w, _ in runs),
                "cpu_s": statistics.median(c for _, c in runs),
                "wall_runs_s": [round(w, 3) for w, _ in runs],
            }
    same = {
        mode: len(set().union(*(digests[(mode, name)] for name, _, _ in found))) == 1
        for mode in modes
    }
    figures = {
        "log": str(log),
        "log_mb": log.stat().st_size / 1e6,
        "hours": hours,
        "rounds": args.rounds,
        "variants": rows,
        "saved": savings(rows, hours),
        "same_bytes": same,
    }
    if args.json:
        print(json.dumps(figures))
        return 0
    print(
        f"{log} ({figures['log_mb']:.0f} MB, ~{hours * 60:.0f} min at 250 Hz); median of {args.rounds} rounds"
    )
    for key, row in rows.items():
        print(
            f"  {key:48s} wall {row['wall_s']:6.2f} s (best {row['best_wall_s']:6.2f})  CPU {row['cpu_s']:5.2f} s  "
            f"(runs {row['wall_runs_s']})"
        )
    for entry in figures["saved"]:
        print(
            f"  {entry['mode']}, {entry['tree']}: {entry['part']} saves {entry['saved_wall_s_per_hour']:+.2f} s of wall time "
            f"(best runs {entry['saved_best_wall_s_per_hour']:+.2f} s; {entry['saved_cpu_s_per_hour']:+.2f} CPU s) "
            f"per hour of log (×{entry['wall_ratio']:.3f})"
        )
    for mode, equal in same.items():
        print(f"  {mode}: every variant's results file {'the same bytes' if equal else 'DIFFERS'}")
    return 0 if all(same.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
