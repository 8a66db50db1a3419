"""Large synthetic CSV v1 logs, written fast, for the streaming tests and ``benchmarks/bench_logs.py``.

Rows carry 1056-like noise around rest (acc ≈ +1 g on z, gyro bias, Earth's field, a compass
dropout of 7 samples each second). The sensor cells of one template chunk are formatted once by
:class:`~imuscope.core.logs.csv_v1_writer.CsvV1Writer`; later chunks only re-format the time column, so hundreds
of MB are written in seconds.
"""

from __future__ import annotations

import gzip
import io

import numpy as np

from imuscope.core.logs.csv_v1_writer import CsvV1Writer
from imuscope.core.samples import SampleBlock

TEMPLATE_ROWS = 10_000


def template_block(
    rows: int = TEMPLATE_ROWS, interval_s: float = 0.004, seed: int = 0
) -> SampleBlock:
    rng = np.random.default_rng(seed)
    acc = rng.normal(0, 280e-6, (rows, 3)) + [0.0, 0.0, 1.0]
    gyro = rng.normal(0, 0.095, (rows, 3)) + [0.05, -0.04, 0.045]
    mag = rng.normal(0, 1.1e-3, (rows, 3)) + [0.0, 0.20, -0.45]
    index = np.arange(rows)
    mag[(index % int(round(1.0 / interval_s))) < 7] = np.nan  # the 1056's compass dropout
    return SampleBlock(index * interval_s, acc, gyro, mag)


def write_synthetic_log(
    path, rows: int, interval_s: float = 0.004, header: dict | None = None
) -> int:
    """Write ``rows`` samples at ``interval_s`` to ``path`` (``.gz`` → gzip, level 1); returns rows written."""
    template = template_block(min(rows, TEMPLATE_ROWS), interval_s)
    text = io.StringIO()
    with CsvV1Writer(
        text, header or {"device": "synthetic 1056", "data_interval_ms": interval_s * 1000}
    ) as writer:
        writer.write(template)
    lines = text.getvalue().split("\n")
    top = lines[: lines.index(",".join(writer.columns)) + 1]
    tails = [
        "," + line.partition(",")[2] for line in lines[len(top) :] if line
    ]  # all but the time cell
    opener = (
        (lambda: gzip.open(path, "wb", compresslevel=1))
        if str(path).endswith(".gz")
        else (lambda: open(path, "wb"))
    )
    with opener() as out:
        out.write(("\n".join(top) + "\n").encode())
        written = 0
        while written < rows:
            count = min(len(tails), rows - written)
            times = ["%.6f" % t for t in ((written + np.arange(count)) * interval_s).tolist()]
            out.write(("\n".join(map(str.__add__, times, tails[:count])) + "\n").encode())
            written += count
    return written
