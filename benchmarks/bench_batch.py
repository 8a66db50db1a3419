"""`imuscope score` of 16 logs with 3 engines: one process, every core (`--jobs 2` here), and a
two-worker Dask LocalCluster on 127.0.0.1, wall clock, the same run. Prints the ratios the docs
quote and checks the three runs' scores agree bit for bit.

    python benchmarks/bench_batch.py [--logs 16] [--seconds 300]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from imuscope.app.cli import main  # noqa: E402
from imuscope.core.logs import CsvV1Writer  # noqa: E402
from imuscope.core.simulator import simulate  # noqa: E402

ENGINES = "tuned,smooth,fusion"
BURN_STEPS = 15_000_000


def burn(steps: int) -> int:
    """Pure arithmetic with no I/O and nothing shared: what two processes gain on it is the most
    this machine gives two processes (its vCPUs may share a physical core or a host quota)."""
    total = 0
    for i in range(steps):
        total += i * i
    return total


def parallel_ceiling() -> float:
    """Speed-up of 4 independent burns on 2 spawned processes over 1 process, the same run."""
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    started = time.perf_counter()
    for _ in range(4):
        burn(BURN_STEPS)
    one = time.perf_counter() - started
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
        pool.submit(burn, 1).result()  # the workers started before the clock
        pool.submit(burn, 1).result()
        started = time.perf_counter()
        list(pool.map(burn, [BURN_STEPS] * 4))
        two = time.perf_counter() - started
    return one / two


SCENARIOS = ("figure8", "walk", "rotate", "mixed")


def _score(args: list[str]) -> tuple[float, dict]:
    out = io.StringIO()
    started = time.perf_counter()
    with contextlib.redirect_stdout(out):
        status = main(["score", *args, "--engines", ENGINES, "--json"])
    elapsed = time.perf_counter() - started
    if status != 0:
        raise SystemExit(f"score exited {status}")
    report = json.loads(out.getvalue())
    for record in report["logs"]:
        for score in record["scores"]:
            score.pop("samples_per_cpu_s")
    return elapsed, report


def main_bench() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=300.0)
    parser.add_argument(
        "--turns", type=int, default=3, help="runs of each, in turns; the best of each is quoted"
    )
    options = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for number in range(options.logs):
            with CsvV1Writer(
                Path(folder) / f"log{number:02d}.csv", {"device": "PhidgetSpatial 3/3/3 1056"}
            ) as writer:
                writer.write(
                    simulate(SCENARIOS[number % 4], duration_s=options.seconds, seed=number + 1)
                )
        from distributed import LocalCluster

        # in turns, best of each: a shared machine's slow moments fall on any of them
        ceilings, times, reports = [], {"one": [], "two": [], "cluster": []}, {}
        with LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=50,
        ) as cluster:
            for _ in range(options.turns):
                ceilings.append(parallel_ceiling())
                for key, args in (
                    ("one", [folder, "--jobs", "1"]),
                    ("two", [folder, "--jobs", "2"]),
                    ("cluster", [folder, "--cluster", cluster.scheduler_address]),
                ):
                    elapsed, reports[key] = _score(args)
                    times[key].append(elapsed)
    one_s, two_s, cluster_s = min(times["one"]), min(times["two"]), min(times["cluster"])
    one, two, clustered = reports["one"], reports["two"], reports["cluster"]
    ceiling = max(ceilings)
    print(
        f"score, {options.logs} logs of {options.seconds:g} s, engines {ENGINES}, wall clock, "
        f"best of {options.turns} turns:"
    )
    print(f"  --jobs 1                    {one_s:7.2f} s")
    print(
        f"  --jobs 2                    {two_s:7.2f} s   {one_s / two_s:.2f}x faster than --jobs 1"
    )
    print(
        f"  this machine's ceiling: 2 processes of pure arithmetic ran at best {ceiling:.2f}x faster than 1;"
    )
    if ceiling > 1.05:
        print(f"  --jobs 2 reaches {(one_s / two_s - 1) / (ceiling - 1):.0%} of that gain")
    else:
        print(
            "  the two vCPUs gave no second core's worth during this run: no parallel gain to reach"
        )
    print(
        f"  Dask LocalCluster, 2 workers{cluster_s:7.2f} s   {cluster_s / two_s:.2f}x the local pool's time"
    )
    print(f"  scores identical: --jobs 2 {two == one}, cluster {clustered == one}")


if __name__ == "__main__":
    main_bench()
