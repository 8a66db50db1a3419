"""Log reading and writing speed, and the memory a streamed read needs.

    python benchmarks/bench_logs.py                # 1-hour 250 Hz CSV v1 log (900k rows), plain + gzip
    python benchmarks/bench_logs.py --big-gb 2     # also stream a 2 GB file (needs the disk space)
    python benchmarks/bench_logs.py --minutes 10 --no-peers --json

Figures printed: write rows/s (CsvV1Writer on sample blocks), read rows/s streaming with
``iter_blocks``, time to the first block (what replay start waits for), peak traced Python memory
while streaming (tracemalloc, a separate pass since tracing slows the read) and the process's
peak RSS. Peers in the same run, on the same file: ``numpy.genfromtxt`` (loads the whole file,
handles empty cells) and ``numpy.loadtxt`` on the columns that are never empty.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from imuscope.core.logs import CsvV1Writer, open_log  # noqa: E402
from imuscope.core.logs.synthetic import template_block, write_synthetic_log  # noqa: E402


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def current_rss_mb() -> float:
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError):
        return float("nan")


def stream(path, chunk_samples=4096) -> dict:
    reader = open_log(path)
    rss_before = current_rss_mb()
    rss_max = rss_before
    start = time.perf_counter()
    first_block_s = None
    rows = 0
    for number, block in enumerate(reader.iter_blocks(chunk_samples)):
        if first_block_s is None:
            first_block_s = time.perf_counter() - start
        rows += len(block)
        if number % 50 == 0:
            rss_max = max(rss_max, current_rss_mb())
    elapsed = time.perf_counter() - start
    return {
        "rows": rows,
        "seconds": elapsed,
        "rows_per_s": rows / elapsed,
        "first_block_s": first_block_s,
        "warnings": len(reader.warnings),
        "rss_growth_while_streaming_mb": rss_max - rss_before,
    }


def traced_peak_mb(function) -> float:
    tracemalloc.start()
    try:
        function()
        return tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


def bench_writer(rows: int, folder: Path) -> dict:
    block = template_block(10_000)
    path = folder / "writer.csv"
    start = time.perf_counter()
    with CsvV1Writer(path, {"device": "bench"}) as writer:
        for _ in range(max(1, rows // len(block))):
            writer.write(block)
            writer.flush()
    elapsed = time.perf_counter() - start
    path.unlink()
    return {"rows": writer.samples_written, "rows_per_s": writer.samples_written / elapsed}


def bench_file(path: Path, peers: bool) -> dict:
    result = {"file_mb": path.stat().st_size / 1e6}
    result.update(stream(path))
    result["traced_peak_mb"] = traced_peak_mb(
        lambda: sum(len(b) for b in open_log(path).iter_blocks(4096))
    )
    result["peak_rss_mb_so_far"] = peak_rss_mb()  # before the peers load the whole file
    if peers and not str(path).endswith(".gz"):
        start = time.perf_counter()
        comments = sum(1 for _ in zip(range(100), open(path)) if _[1].startswith("#"))
        whole = np.genfromtxt(path, delimiter=",", skip_header=comments + 1, usecols=range(10))
        result["peer_genfromtxt_rows_per_s"] = whole.shape[0] / (time.perf_counter() - start)
        del whole
        start = time.perf_counter()
        part = np.loadtxt(path, delimiter=",", skiprows=comments + 1, usecols=range(7))
        result["peer_loadtxt_7cols_rows_per_s"] = part.shape[0] / (time.perf_counter() - start)
        del part
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0, help="log length (default 60)")
    parser.add_argument(
        "--rate-hz", type=float, default=250.0, help="sample rate (default 250, the 1056's)"
    )
    parser.add_argument(
        "--big-gb", type=float, default=0.0, help="also stream a file of this many GB"
    )
    parser.add_argument("--no-peers", action="store_true", help="skip the numpy peers")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--folder", type=Path, default=None, help="where to write the files (default: a temp dir)"
    )
    args = parser.parse_args(argv)

    folder = Path(tempfile.mkdtemp(prefix="imuscope-bench-", dir=args.folder))
    rows = int(args.minutes * 60 * args.rate_hz)
    interval_s = 1.0 / args.rate_hz
    report = {"rows": rows, "rate_hz": args.rate_hz}
    try:
        report["writer"] = bench_writer(min(rows, 200_000), folder)
        for name in ("log.csv", "log.csv.gz"):
            path = folder / name
            start = time.perf_counter()
            write_synthetic_log(path, rows, interval_s)
            report.setdefault("generate_s", {})[name] = time.perf_counter() - start
            report[name] = bench_file(path, peers=not args.no_peers)
            path.unlink()
        if args.big_gb > 0:
            free = shutil.disk_usage(folder).free
            need = args.big_gb * 1e9 * 1.05
            if free < need:
                report["big"] = {
                    "skipped": f"needs {need / 1e9:.1f} GB free in {folder}, has {free / 1e9:.1f}"
                }
            else:
                path = folder / "big.csv"
                big_rows = int(args.big_gb * 1e9 / 90)  # ~90 bytes a row
                start = time.perf_counter()
                write_synthetic_log(path, big_rows, interval_s)
                report["big"] = {"generate_s": time.perf_counter() - start}
                report["big"].update(bench_file(path, peers=False))
                path.unlink()
        report["peak_rss_mb"] = peak_rss_mb()
    finally:
        shutil.rmtree(folder, ignore_errors=True)

    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"imuscope log benchmark: {rows} rows ({args.minutes:g} min at {args.rate_hz:g} Hz)")
    print(f"  CsvV1Writer                       {report['writer']['rows_per_s']:>12,.0f} rows/s")
    for name in ("log.csv", "log.csv.gz", "big"):
        if name not in report:
            continue
        r = report[name]
        if "skipped" in r:
            print(f"  {name:<10} skipped: {r['skipped']}")
            continue
        print(
            f"  {name:<10} {r['file_mb']:>8.0f} MB  read {r['rows_per_s']:>12,.0f} rows/s  "
            f"({r['seconds']:.1f} s, first block after {r['first_block_s'] * 1000:.1f} ms, "
            f"peak traced memory {r['traced_peak_mb']:.1f} MB, RSS growth while streaming "
            f"{r['rss_growth_while_streaming_mb']:.1f} MB)"
        )
        if "peer_genfromtxt_rows_per_s" in r:
            print(
                f"  {'':<10} peers: numpy.genfromtxt {r['peer_genfromtxt_rows_per_s']:,.0f} rows/s (whole file "
                f"in memory), numpy.loadtxt 7 full columns {r['peer_loadtxt_7cols_rows_per_s']:,.0f} rows/s"
            )
    print(f"  process peak RSS at the end (after the peers) {report['peak_rss_mb']:.0f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
