"""CSV writing speed: imuscope.core.logs.csvformat against the previous writers and numpy.savetxt, same run.

    .venv/bin/python benchmarks/bench_csv.py [--rows 900000] [--seconds 3600] [--json]

1. Formatters on ``--rows`` rows of the results CSV's 15 fixed columns (time, unit quaternion,
   acceleration, velocity, position, stationary; their decimals), written to a temporary file:
   Python ``%``-formatting (one row-format string per row, what the CSV v1 writer did),
   ``numpy.savetxt`` (the peer: printf per value), the previous vectorised results writer
   (3-digit tables, byte-column buffer, transposed), and ``imuscope.core.logs.csvformat.iter_rows``; and,
   when they are installed (they are not the project's dependencies), the well-kept columnar
   writers as peers: ``polars.DataFrame.write_csv(float_precision=6)`` (multi-threaded Rust; one
   precision for every column, so its quaternions get 6 decimals instead of 9) and
   ``pyarrow.csv.write_csv`` on the columns rounded to their decimals (C++; shortest text, no
   trailing zeros). CPU time counts every thread, so the wall time is printed beside it.
2. The two writers end to end, before and after: ``write_results_csv`` on the ``seed`` engine's
   results of ``--seconds`` of the simulator's ``mixed`` scenario at 250 Hz (with diagnostics),
   and ``CsvV1Writer`` on that log (blocks of one minute) — the previous versions are kept below,
   verbatim in behaviour, only to measure them.
3. ``imuscope bench``'s measurement for the ``seed`` engine: engine alone, pipeline, CSV, and the
   pipeline's overhead over the engine without and with CSV out (issue 4: ≤ 30 %); and the floor
   under any formatter: writing the same file's finished text, as a share of the engine's time.

Timing: CPU seconds of this process (``time.process_time``), best of ``--repeats``.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from imuscope.core.logs.csvformat import iter_rows  # noqa: E402
from imuscope.core.logs.csv_v1 import FLAG_LETTERS, SENSOR_FIELDS, TRUTH_COLUMNS  # noqa: E402
from imuscope.core.logs.csv_v1_writer import CsvV1Writer  # noqa: E402
from imuscope.core.logs.results import RESULT_COLUMNS  # noqa: E402
from imuscope.core.logs.results_csv import FIXED_DECIMALS, diagnostic_columns, write_results_csv  # noqa: E402


def cpu_seconds(fn, repeats: int) -> float:
    return cpu_and_wall_seconds(fn, repeats)[0]


def cpu_and_wall_seconds(fn, repeats: int) -> tuple[float, float]:
    """Best CPU seconds (all threads of this process) and best wall seconds of ``repeats`` runs."""
    best_cpu = best_wall = float("inf")
    for _ in range(repeats):
        cpu, wall = time.process_time(), time.perf_counter()
        fn()
        best_cpu = min(best_cpu, time.process_time() - cpu)
        best_wall = min(best_wall, time.perf_counter() - wall)
    return max(best_cpu, 1e-9), max(best_wall, 1e-9)


def columnar_peers(columns, decimals, path) -> list[tuple[str, object]]:
    """(name, writer) of polars and pyarrow when importable; each writes ``path``."""
    peers = []
    names = [f"c{i}" for i in range(len(columns))]
    try:
        import polars
    except ImportError:
        pass
    else:

        def polars_csv():
            frame = polars.DataFrame({n: c for n, c in zip(names, columns)})
            frame.write_csv(path, include_header=False, float_precision=6)

        peers.append((f"polars {polars.__version__} write_csv (peer)", polars_csv))
    try:
        import pyarrow
        import pyarrow.csv
    except ImportError:
        pass
    else:

        def arrow_csv():
            rounded = {
                n: (np.round(c, d) if d else np.asarray(c, np.int8))
                for n, c, d in zip(names, columns, decimals)
            }
            options = pyarrow.csv.WriteOptions(include_header=False)
            pyarrow.csv.write_csv(pyarrow.table(rounded), path, write_options=options)

        peers.append((f"pyarrow {pyarrow.__version__} csv.write_csv (peer)", arrow_csv))
    return peers


def fixed_columns(rows: int, seed: int = 0) -> list[np.ndarray]:
    """Realistic results columns: 250 Hz time, unit quaternions, acc/vel/pos of a random walk."""
    rng = np.random.default_rng(seed)
    time_s = np.arange(rows) * 0.004
    quat = rng.normal(size=(rows, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    acc = rng.normal(0, 0.3, (rows, 3))
    vel = np.cumsum(acc, axis=0) * 0.004 * 0.05
    pos = np.cumsum(vel, axis=0) * 0.004
    stationary = rng.random(rows) < 0.4
    return [time_s, *quat.T, *acc.T, *vel.T, *pos.T, stationary]


# --- the previous writers (measured for the before/after figures only) -----------------------
def percent_rows(columns, decimals, out) -> None:
    """Python %-formatting, one row format per row (the CSV v1 writer's former method)."""
    row_format = ",".join(f"%.{d}f" for d in decimals)
    rows = np.column_stack([np.asarray(c, float) for c in columns]).tolist()
    out.write(("\n".join([row_format % tuple(row) for row in rows]) + "\n").encode())


_DIGITS3 = np.array([list(f"{i:03d}".encode()) for i in range(1000)], np.uint8)
_LEAD3 = np.array(
    [
        [
            0 if c == ord("0") and f"{i:03d}"[: k + 1] == "0" * (k + 1) else c
            for k, c in enumerate(f"{i:03d}".encode())
        ]
        for i in range(1000)
    ],
    np.uint8,
)
_LEAD3_UNITS = _LEAD3.copy()
_LEAD3_UNITS[0, 2] = ord("0")


def previous_numpy_rows(columns, decimals, out, chunk_rows: int = 100_000) -> None:
    """The former results writer: 3-digit tables into a (width, N) byte buffer, transposed,
    padding removed with a boolean mask (decimals multiples of 3)."""
    n = len(columns[0])
    for start in range(0, n, chunk_rows):
        stop = min(n, start + chunk_rows)
        plans = []
        for values, d in zip(columns, decimals):
            values = np.asarray(values[start:stop], float)
            finite = np.isfinite(values)
            v = np.where(finite, values, 0.0)
            scaled = np.rint(np.abs(v) * 10**d).astype(np.int64)
            integer, fraction = np.divmod(scaled, 10**d)
            groups = max(1, -(-len(str(int(integer.max()))) // 3))
            plans.append(
                (
                    finite,
                    (v < 0) & (scaled > 0),
                    integer,
                    fraction,
                    groups,
                    d,
                    1 + 3 * groups + (1 + d if d else 0),
                )
            )
        buf = np.empty((sum(p[-1] + 1 for p in plans), stop - start), np.uint8)
        r = 0
        for finite, negative, integer, fraction, groups, d, width in plans:
            rows = buf[r : r + width]
            rows[0] = np.where(negative, ord("-"), 0)
            leading = np.ones(len(integer), bool)
            i = 1
            for k in range(groups - 1, -1, -1):
                g = (integer // 1000**k) % 1000
                table = _LEAD3_UNITS if k == 0 else _LEAD3
                for j in range(3):
                    rows[i + j] = np.where(leading, table[:, j][g], _DIGITS3[:, j][g])
                leading &= g == 0
                i += 3
            if d:
                rows[i] = ord(".")
                i += 1
                for k in range(d // 3 - 1, -1, -1):
                    g = (fraction // 1000**k) % 1000
                    for j in range(3):
                        rows[i + j] = _DIGITS3[:, j][g]
                    i += 3
            if not finite.all():
                rows[:, ~finite] = 0
            buf[r + width] = ord(",")
            r += width + 1
        buf[r - 1] = ord("\n")
        text = np.ascontiguousarray(buf.T).ravel()
        out.write(text[text != 0].tobytes())


def previous_write_results_csv(results, path) -> None:
    extra = diagnostic_columns(results)
    names = list(RESULT_COLUMNS) + [name for name, _, _ in extra]
    fixed = results.fixed_columns()
    columns = [fixed[:, i] for i in range(15)] + [v.astype(float) for _, v, _ in extra]
    with open(path, "wb") as out:
        out.write((",".join(names) + "\n").encode())
        previous_numpy_rows(columns, list(FIXED_DECIMALS) + [d for _, _, d in extra], out)


class PreviousCsvV1Writer(CsvV1Writer):
    """CsvV1Writer with its former %-formatting ``_format_rows`` (no extra columns here)."""

    _FORMATS = {
        "time_s": "%.6f",
        "acc": "%.6f",
        "gyro": "%.4f",
        "mag": "%.6f",
        "true_quat": "%.8f",
        "true_pos_m": "%.6f",
        "moving": "%.0f",
    }

    def _format_rows(self, block) -> str:
        n = len(block)
        numeric, formats = [block.time_s.reshape(n, 1)], [self._FORMATS["time_s"]]
        for sensor, name in SENSOR_FIELDS.items():
            numeric.append(getattr(block, name))
            formats += [self._FORMATS[sensor]] * 3
        if self._truth:
            for name, cols in TRUTH_COLUMNS.items():
                value = getattr(block, name)
                value = np.full((n, len(cols)), np.nan) if value is None else value
                numeric.append(np.asarray(value, dtype=float).reshape(n, len(cols)))
                formats += [self._FORMATS[name]] * len(cols)
        values = np.concatenate(numeric, axis=1)
        values[~np.isfinite(values)] = np.nan
        letters = []
        for sensor, name in SENSOR_FIELDS.items():
            flagged = np.all(np.isfinite(getattr(block, name)), axis=1) & ~getattr(
                block, f"{sensor}_valid"
            )
            if flagged.any():
                letters.append(np.where(flagged, FLAG_LETTERS[sensor], ""))
        flags = [""] * n
        if letters:
            joined = letters[0]
            for more in letters[1:]:
                joined = np.char.add(joined, more)
            flags = joined.tolist()
        row_format = ",".join(formats) + ",%s"
        text = (
            "\n"
            + "\n".join([row_format % (*row, flag) for row, flag in zip(values.tolist(), flags)])
            + "\n"
        )
        text = (
            text.replace(",nan,", ",,")
            .replace(",nan,", ",,")
            .replace("\nnan,", "\n,")
            .replace(",nan\n", ",\n")
        )
        return text[1:]


# --- measurements ------------------------------------------------------------------------------
def bench_formatters(rows: int, repeats: int, tmp: str) -> list[dict]:
    columns = fixed_columns(rows)
    decimals = list(FIXED_DECIMALS)
    path = os.path.join(tmp, "rows.csv")
    data = np.column_stack([np.asarray(c, float) for c in columns])
    fmt = [f"%.{d}f" for d in decimals]

    def write(fn):
        def run():
            with open(path, "wb") as out:
                fn(out)

        return run

    def new(out):
        for text in iter_rows(columns, decimals):
            out.write(text)

    cases = [
        (
            "Python %-format rows (former CSV v1 method)",
            write(lambda out: percent_rows(columns, decimals, out)),
            1,
        ),
        (
            "numpy.savetxt (peer)",
            write(lambda out: np.savetxt(out, data, fmt=fmt, delimiter=",")),
            1,
        ),
        (
            "previous numpy results writer",
            write(lambda out: previous_numpy_rows(columns, decimals, out)),
            repeats,
        ),
        ("imuscope.core.logs.csvformat", write(new), repeats),
    ]
    cases += [(name, fn, repeats) for name, fn in columnar_peers(columns, decimals, path)]
    table = []
    for name, fn, reps in cases:
        cpu, wall = cpu_and_wall_seconds(fn, reps)
        table.append(
            {
                "method": name,
                "rows": rows,
                "columns": len(columns),
                "rows_per_s": rows / cpu,
                "wall_rows_per_s": rows / wall,
                "bytes": os.path.getsize(path),
            }
        )
    return table


def bench_writers(seconds: float, repeats: int, tmp: str) -> tuple[list[dict], object]:
    from imuscope.app.commands.bench import make_log
    from imuscope.core.motion.pipeline import process_block

    block = make_log(seconds)
    results = process_block(block, engine="seed", offline=False)
    n = len(results)
    out = os.path.join(tmp, "results.csv")
    table = []
    for name, fn in (
        ("write_results_csv, previous", lambda: previous_write_results_csv(results, out)),
        (
            "write_results_csv, imuscope.core.logs.results_csv",
            lambda: write_results_csv(results, out),
        ),
    ):
        table.append({"writer": name, "rows": n, "rows_per_s": n / cpu_seconds(fn, repeats)})
    minute = 250 * 60

    def log_writer(cls):
        def run():
            with cls(os.path.join(tmp, "log.csv"), {"device": "bench"}) as writer:
                for start in range(0, len(block), minute):
                    writer.write(block.take(slice(start, start + minute)))

        return run

    for name, cls in (
        ("CsvV1Writer, previous (%-format)", PreviousCsvV1Writer),
        ("CsvV1Writer, imuscope.core.logs.csvformat", CsvV1Writer),
    ):
        table.append(
            {
                "writer": name,
                "rows": len(block),
                "rows_per_s": len(block) / cpu_seconds(log_writer(cls), repeats),
            }
        )
    return table, block


def bench_pipeline(block, tmp: str) -> dict:
    from imuscope.app.commands.bench import measure
    from imuscope.core.motion.pipeline import process_block

    row = measure(block, engines=["seed"], peers=False)["engines"][0]
    engine_s = row["samples"] / row["engine_samples_per_s"]
    process_s = row["samples"] / row["process_samples_per_s"]
    row["overhead_with_csv_pct"] = 100.0 * (process_s - engine_s) / engine_s
    # the floor under any formatter: handing the finished text of the same file to the OS
    path = os.path.join(tmp, "floor.csv")
    write_results_csv(process_block(block, engine="seed"), path)
    text = memoryview(Path(path).read_bytes())

    def write_text():
        with open(path, "wb") as out:
            for start in range(0, len(text), 1 << 21):
                out.write(text[start : start + (1 << 21)])

    row["csv_bytes"] = len(text)
    row["write_only_pct_of_engine"] = 100.0 * cpu_seconds(write_text, 2) / engine_s
    return row


def lines_differing_from_previous(rows: int = 100_000) -> int:
    """Lines where the new formatter's text differs from the previous results writer's (which
    rounded |v|·10^d in floating point, so it could differ only next to a rounding tie)."""
    columns = fixed_columns(rows, seed=1)
    a = io.BytesIO()
    previous_numpy_rows(columns, list(FIXED_DECIMALS), a)
    b = b"".join(iter_rows(columns, list(FIXED_DECIMALS)))
    return sum(x != y for x, y in zip(a.getvalue().split(b"\n"), b.split(b"\n")))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rows", type=int, default=900_000)
    parser.add_argument(
        "--seconds", type=float, default=3600.0, help="length of the simulated 250 Hz log"
    )
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        differing = lines_differing_from_previous()
        formatters = bench_formatters(args.rows, args.repeats, tmp)
        writers, block = bench_writers(args.seconds, args.repeats, tmp)
        pipeline = bench_pipeline(block, tmp)
    result = {
        "lines_differing_from_previous_of_100k": differing,
        "formatters": formatters,
        "writers": writers,
        "seed_pipeline": pipeline,
    }
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"formatters, {args.rows} rows x 15 columns (results CSV's fixed columns), CPU and wall time:"
    )
    for r in formatters:
        print(
            f"  {r['method']:<46}{r['rows_per_s']:>12,.0f} rows/s CPU{r['wall_rows_per_s']:>12,.0f} rows/s wall"
            f"  ({r['bytes'] / r['rows']:.0f} B/row)"
        )
    print(f"  lines of 100k where the new text differs from the previous writer's: {differing}")
    print(f"writers end to end ({args.seconds:.0f} s at 250 Hz, simulator 'mixed'):")
    for r in writers:
        print(f"  {r['writer']:<46}{r['rows_per_s']:>14,.0f} rows/s")
    p = pipeline
    print(
        f"seed engine, {p['samples']} samples: engine {p['engine_samples_per_s']:,.0f}/s, "
        f"pipeline {p['pipeline_samples_per_s']:,.0f}/s, CSV {p['csv_samples_per_s']:,.0f}/s, "
        f"pipeline+CSV {p['process_samples_per_s']:,.0f}/s"
    )
    print(
        f"  overhead over the engine: {p['pipeline_overhead_pct']:.0f} % without CSV, "
        f"{p['overhead_with_csv_pct']:.0f} % with CSV (one after the other on one core; `imuscope bench` times process with the CSV on a second core)"
    )
    print(
        f"  writing the finished text alone ({p['csv_bytes'] / 1e6:.0f} MB, no formatting): "
        f"{p['write_only_pct_of_engine']:.0f} % of the engine's time"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
