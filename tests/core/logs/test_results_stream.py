"""imuscope.core.motion.pipeline.stream_block and imuscope.core.logs.results_csv.ResultsCsvWriter: the rows of process_block,
handed over as they are computed and written on a thread of their own (``imuscope process``)."""

from __future__ import annotations

import errno
import gzip

import numpy as np
import pytest

import imuscope.core.logs.results_csv
from imuscope.core.motion.pipeline import process_block, stream_block
from imuscope.core.logs.results_csv import ResultsCsvWriter, write_results_csv
from imuscope.core.logs.results import RESULT_COLUMNS, Results
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate


@pytest.fixture(scope="module")
def block_with_a_silence() -> SampleBlock:
    """40 s of a walk with the cable out for 2 s in the middle: two runs of samples."""
    block = simulate("walk", duration_s=40, seed=5)
    keep = (block.time_s < 18.0) | (block.time_s > 20.0)
    return block.take(np.flatnonzero(keep))


def assert_same_rows(streamed, batch, engine):
    assert len(streamed) == len(batch), engine
    np.testing.assert_array_equal(streamed.time_s, batch.time_s)
    np.testing.assert_allclose(streamed.quat, batch.quat, atol=1e-9, err_msg=engine)
    np.testing.assert_allclose(streamed.lin_acc_mps2, batch.lin_acc_mps2, atol=1e-9, err_msg=engine)
    np.testing.assert_allclose(streamed.vel_mps, batch.vel_mps, atol=1e-7, err_msg=engine)
    np.testing.assert_allclose(streamed.pos_m, batch.pos_m, atol=1e-6, err_msg=engine)
    assert (streamed.stationary == batch.stationary).all(), engine
    assert sorted(streamed.diagnostics) == sorted(batch.diagnostics), engine
    for name, value in batch.diagnostics.items():
        np.testing.assert_allclose(
            np.asarray(streamed.diagnostics[name], float),
            np.asarray(value, float),
            atol=1e-9,
            err_msg=f"{engine} {name}",
        )


@pytest.mark.parametrize("engine", ["seed", "seed-compass", "vqf", "tuned", "fusion"])
def test_a_causal_run_streamed_in_chunks_gives_the_batch_rows(block_with_a_silence, engine):
    block = block_with_a_silence
    parts = []
    stream_block(block, parts.append, engine=engine, chunk_samples=1500)
    assert len(parts) >= len(block) // 1500 - 1  # handed over as computed, not at the end
    assert all(
        sorted(p.diagnostics) == sorted(parts[0].diagnostics) for p in parts
    )  # one set of columns
    assert_same_rows(Results.concat(parts), process_block(block, engine=engine), engine)


@pytest.mark.parametrize("engine", ["smooth", "vqf-offline"])
def test_an_offline_run_comes_whole_once_per_run_of_samples(block_with_a_silence, engine):
    parts = []
    stream_block(
        block_with_a_silence, parts.append, engine=engine, offline=True, chunk_samples=1500
    )
    assert len(parts) == 2  # before and after the silence
    batch = process_block(block_with_a_silence, engine=engine, offline=True)
    joined = Results.concat(parts)
    np.testing.assert_array_equal(joined.pos_m, batch.pos_m)
    np.testing.assert_array_equal(joined.quat, batch.quat)


def test_the_written_file_holds_the_rows_the_writer_keeps(tmp_path, block_with_a_silence):
    block = block_with_a_silence
    path = tmp_path / "out.csv"
    with ResultsCsvWriter(path, keep_rows=len(block)) as writer:
        stream_block(block, writer.put, engine="vqf", chunk_samples=2000)
    assert writer.rows == len(block) == len(writer.results)
    assert not (tmp_path / "out.csv.part").exists()
    write_results_csv(writer.results, tmp_path / "again.csv")
    assert path.read_bytes() == (tmp_path / "again.csv").read_bytes()
    assert_same_rows(writer.results, process_block(block, engine="vqf"), "vqf")
    header = path.read_text().split("\n", 1)[0].split(",")
    assert header[:15] == list(RESULT_COLUMNS) and "gyro_bias_x_dps" in header


def test_an_offline_runs_rows_are_kept_without_a_copy_and_written_as_the_batch_writes_them(
    tmp_path, block_with_a_silence
):
    block = block_with_a_silence
    with ResultsCsvWriter(tmp_path / "out.csv", keep_rows=len(block)) as writer:
        stream_block(block, writer.put, engine="smooth", offline=True)
    batch = process_block(block, engine="smooth", offline=True)
    np.testing.assert_array_equal(writer.results.pos_m, batch.pos_m)
    write_results_csv(batch, tmp_path / "batch.csv")
    assert (tmp_path / "out.csv").read_bytes() == (tmp_path / "batch.csv").read_bytes()


def test_a_gz_name_gets_a_compressed_file(tmp_path):
    block = simulate("rest", duration_s=3, seed=1)
    with ResultsCsvWriter(tmp_path / "out.csv.gz") as writer:
        stream_block(block, writer.put, engine="vqf", chunk_samples=200)
    with gzip.open(tmp_path / "out.csv.gz", "rb") as packed:
        lines = packed.read().decode().splitlines()
    assert len(lines) == 1 + len(block)
    assert lines[0].startswith("time_s,qw,qx,qy,qz")


def test_a_run_that_fails_leaves_the_older_file_as_it_was(tmp_path, block_with_a_silence):
    path = tmp_path / "out.csv"
    path.write_text("the results of yesterday\n")
    handed = []

    class PipelineBroke(Exception):
        pass

    with pytest.raises(PipelineBroke):
        with ResultsCsvWriter(path) as writer:

            def put(part):
                if len(handed) == 3:
                    raise PipelineBroke("the engine gave up")
                handed.append(part)
                writer.put(part)

            stream_block(block_with_a_silence, put, engine="seed", chunk_samples=500)
    assert path.read_text() == "the results of yesterday\n"
    assert list(tmp_path.iterdir()) == [path]  # no partial file left behind


def test_a_full_disk_is_raised_and_the_older_file_kept(tmp_path, block_with_a_silence, monkeypatch):
    path = tmp_path / "out.csv"
    path.write_text("the results of yesterday\n")
    monkeypatch.setattr(
        imuscope.core.logs.results_csv,
        "_open_for_writing",
        lambda *_a, **_k: open("/dev/full", "wb", buffering=0),
    )
    with pytest.raises(OSError) as caught:
        with ResultsCsvWriter(path) as writer:
            stream_block(block_with_a_silence, writer.put, engine="seed", chunk_samples=500)
    assert caught.value.errno == errno.ENOSPC
    assert path.read_text() == "the results of yesterday\n"


def test_no_rows_give_the_header_alone(tmp_path):
    with ResultsCsvWriter(tmp_path / "out.csv", keep_rows=0) as writer:
        stream_block(simulate("rest", duration_s=1, seed=1)[:0], writer.put)
    assert (tmp_path / "out.csv").read_text() == ",".join(RESULT_COLUMNS) + "\n"
    assert len(writer.results) == 0 and writer.rows == 0


def test_rows_that_change_their_columns_mid_file_are_refused(tmp_path):
    block = simulate("rest", duration_s=2, seed=1)
    first = process_block(block[:200], engine="vqf")
    second = process_block(block[200:], engine="seed")
    with pytest.raises(ValueError, match="columns changed"):
        with ResultsCsvWriter(tmp_path / "out.csv") as writer:
            writer.put(first)
            writer.put(second)
    assert not (tmp_path / "out.csv").exists()


@pytest.mark.parametrize(
    "n, chunk",
    [
        (1, 65536),
        (4095, 65536),
        (4096, 65536),
        (5000, 65536),
        (65536, 65536),
        (131073, 65536),
        (900000, 65536),
        (9499, 1500),
    ],
)
def test_chunks_tile_the_run_and_end_small(n, chunk):
    from imuscope.core.motion.pipeline import SMALLEST_CHUNK, chunk_bounds

    bounds = chunk_bounds(n, chunk)
    assert bounds[0][0] == 0 and bounds[-1][1] == n
    assert all(stop == next_start for (_, stop), (next_start, _) in zip(bounds, bounds[1:]))
    assert all(0 < stop - start <= chunk for start, stop in bounds)
    # what a writer on the other core is left with once the last rows are computed
    assert bounds[-1][1] - bounds[-1][0] <= SMALLEST_CHUNK
