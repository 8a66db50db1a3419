"""Large logs stream with bounded memory (a one-hour log starts replay without being loaded whole).

The 2 GB case is measured by ``benchmarks/bench_logs.py --big-gb 2``; here a ~50 MB file shows
the bound: peak traced memory while streaming it is a small fraction of the file's size.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log
from imuscope.core.logs.synthetic import write_synthetic_log
from imuscope.core.logs.textio import MAX_LINE_BYTES

ROWS = 550_000  # ~37 min at 250 Hz, ~50 MB of CSV v1


@pytest.fixture(scope="module")
def big_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("big") / "big.csv"
    write_synthetic_log(path, ROWS)
    return path


def test_streaming_memory_is_bounded_far_below_file_size(big_log):
    size = big_log.stat().st_size
    assert size > 45e6
    reader = open_log(big_log)
    rows, last_time = 0, -1.0
    tracemalloc.start()
    try:
        for block in reader.iter_blocks(chunk_samples=4096):
            assert block.time_s[0] >= last_time
            rows += len(block)
            last_time = block.time_s[-1]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert rows == ROWS and reader.warnings == []
    assert last_time == pytest.approx((ROWS - 1) * 0.004)
    assert peak < size / 5 and peak < 10e6, (
        f"peak {peak / 1e6:.1f} MB for a {size / 1e6:.0f} MB file"
    )


def test_first_block_arrives_without_reading_the_file(big_log):
    reader = open_log(big_log)
    start = time.perf_counter()
    first = next(iter(reader.iter_blocks(chunk_samples=256)))
    elapsed = time.perf_counter() - start
    assert len(first) == 256 and first.time_s[0] == 0.0
    assert elapsed < 0.5  # reading the whole 50 MB takes seconds


def test_compass_dropouts_survive_streaming(big_log):
    reader = open_log(big_log)
    block = next(iter(reader.iter_blocks(chunk_samples=500)))
    # 7 samples without compass at the start of each second (synthetic 1056 dropout)
    assert np.count_nonzero(~block.mag_valid) == 14 and block.acc_valid.all()


def test_a_file_without_newlines_is_refused_not_loaded(tmp_path):
    path = tmp_path / "one_line.csv"
    with open(path, "wb") as out:
        out.write(b"# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n")
        block = b"1," * (1 << 16)
        for _ in range((MAX_LINE_BYTES // len(block)) + 4):
            out.write(block)
    tracemalloc.start()
    try:
        with pytest.raises(LogFormatError, match="longer than") as info:
            open_log(path).read_all()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert info.value.line == 3
    assert peak < 8 * MAX_LINE_BYTES


def test_long_lines_make_smaller_chunks_not_bigger_memory(tmp_path):
    long_cell = "1" * 200_000  # 200 kB lines, each under the line limit
    path = tmp_path / "wide.csv"
    with open(path, "w") as out:
        out.write("# imuscope log v1\ntime_s,note\n")
        for i in range(200):
            out.write(f"{i * 0.004:.3f},{long_cell}\n")
    reader = open_log(path)
    sizes = [len(b) for b in reader.iter_blocks(chunk_samples=4096)]
    assert sum(sizes) == 200 and max(sizes) < 200  # split although 4096 were asked for


@pytest.mark.parametrize("marker_column", [False, True])
def test_streamed_blocks_hold_their_own_samples_and_nothing_of_the_parse(tmp_path, marker_column):
    """A column taken as a view of a parsed chunk would keep every column of it alive for as long
    as the block: a loaded log would hold twice its size."""
    import dataclasses

    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.simulator import simulate

    block = simulate("mixed", duration_s=120.0, seed=1)
    if marker_column:
        block = dataclasses.replace(
            block, extra={"marker": np.where(np.arange(len(block)) % 1000 == 0, 1.0, np.nan)}
        )
    path = tmp_path / "two-minutes.csv"
    with CsvV1Writer(path, {"device": "PhidgetSpatial 3/3/3 1056"}) as writer:
        writer.write(block)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        blocks = list(open_log(path).iter_blocks(chunk_samples=5000))
        held = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()

    def own_bytes(b) -> int:
        arrays = [getattr(b, f.name) for f in dataclasses.fields(b)] + list(b.extra.values())
        return sum(a.nbytes for a in arrays if isinstance(a, np.ndarray))

    own = sum(own_bytes(b) for b in blocks)
    assert sum(len(b) for b in blocks) == len(block)
    assert held < 1.2 * own, f"the blocks hold {held / own:.2f}× their own arrays"
