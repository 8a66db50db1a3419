"""Batches on every core (imuscope.core.batch): the same results as one log after another, bit for bit and
in the same order; one failing log named and the others done; progress a person can read; and
the same results through a Dask cluster of two worker processes on 127.0.0.1."""

from __future__ import annotations

import io
import json
import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.batch import BatchProgress, TaskResult, parse_jobs, run_batch
from imuscope.core.logs import CsvV1Writer
from imuscope.core.simulator import simulate


def slow_then_fast(item: int) -> float:
    """A task whose first inputs finish last: results must still come back in the inputs' order."""
    time.sleep(0.05 * (4 - item % 4))
    rng = np.random.default_rng(item)
    return float(
        np.sum(np.sin(rng.standard_normal(10_000)) ** 2)
    )  # a float that shows any change of arithmetic


def fails_on_three(item: int) -> int:
    if item == 3:
        raise ValueError(f"log {item}: cannot be read")
    return item * 10


def test_a_pool_gives_the_plain_loops_results_in_the_inputs_order():
    items = list(range(8))
    alone = list(run_batch(slow_then_fast, items, jobs=1))
    pooled = list(run_batch(slow_then_fast, items, jobs=2))
    assert [r.index for r in pooled] == items and [r.item for r in pooled] == items
    assert [r.value for r in pooled] == [r.value for r in alone]  # == on floats: bit for bit
    assert all(r.ok for r in pooled)


@pytest.mark.parametrize("jobs", [1, 2])
def test_one_failing_task_is_reported_with_its_reason_and_the_others_are_done(jobs):
    results = list(run_batch(fails_on_three, range(6), jobs=jobs))
    assert [r.value for r in results if r.ok] == [0, 10, 20, 40, 50]
    failed = [r for r in results if not r.ok]
    assert failed == [TaskResult(3, 3, None, "ValueError: log 3: cannot be read")]


def test_a_cancelled_batch_stops_handing_out_tasks():
    cancel = threading.Event()
    seen = []
    for result in run_batch(slow_then_fast, range(40), jobs=2, cancel=cancel):
        seen.append(result.index)
        cancel.set()
    assert 1 <= len(seen) < 40


def test_jobs_are_checked_as_the_command_line_gives_them():
    assert parse_jobs("3") == 3 and parse_jobs("0") >= 1 and parse_jobs("auto") >= 1
    for bad in ("-1", "two", "1000"):
        with pytest.raises(ValueError, match="--jobs"):
            parse_jobs(bad)
    with pytest.raises(SystemExit):
        main(["score", "x.csv", "--jobs", "two"])


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_progress_is_silent_for_a_quick_batch_and_tells_done_elapsed_and_left_for_a_long_one():
    clock, stream = FakeClock(), io.StringIO()
    quick = BatchProgress("score", stream, clock=clock)
    clock.now = 0.5
    quick(1, 2)
    quick(2, 2)
    assert stream.getvalue() == ""
    clock.now, stream = 0.0, io.StringIO()
    slow = BatchProgress("score", stream, quiet_s=2.0, every_s=5.0, clock=clock)
    for done, at in ((1, 3.0), (2, 4.0), (3, 9.0), (4, 12.0)):
        clock.now = at
        slow(done, 4)
    lines = stream.getvalue().splitlines()
    # plain lines (not a terminal), at most every 5 s, and always the last
    assert lines == [
        "score: 1 of 4 done, 3 s elapsed, about 9 s left",
        "score: 3 of 4 done, 9 s elapsed, about 3 s left",
        "score: 4 of 4 done, 12 s elapsed",
    ]


def test_progress_on_a_terminal_is_one_bar_redrawn_in_place():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    clock, stream = FakeClock(), Terminal()
    bar = BatchProgress("process", stream, clock=clock)
    for done in (1, 2):
        clock.now = 3.0 * done
        bar(done, 2)
    text = stream.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and text.count("\n") == 1
    assert (
        "[##########..........] process: 1 of 2 done" in text and "2 of 2 done, 6 s elapsed" in text
    )


@pytest.fixture(scope="module")
def trials(tmp_path_factory):
    """Four short simulated recordings with truth, and one that cannot be read."""
    folder = tmp_path_factory.mktemp("batch-trials")
    for number, scenario in enumerate(("figure8", "rotate", "walk", "figure8")):
        with CsvV1Writer(
            folder / f"t{number}.csv", {"device": "PhidgetSpatial 3/3/3 1056"}
        ) as writer:
            writer.write(simulate(scenario, duration_s=6.0, seed=number + 1))
    (folder / "t9-broken.csv").write_text(
        "# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n0.0,0,0,abc\n"
    )
    return folder


def _without_timing(report: dict) -> dict:
    for record in report["logs"]:
        for score in record["scores"]:
            score.pop("samples_per_cpu_s")
    return report


def _problems(err: str) -> list[str]:
    """What stderr says went wrong, without the progress lines (their timing differs run to run)."""
    return [line for line in err.splitlines() if " done, " not in line]


def _score_json(args, capsys) -> tuple[int, dict, str]:
    status = main(["score", *args, "--engines", "tuned,seed", "--json"])
    captured = capsys.readouterr()
    return status, json.loads(captured.out), captured.err


def test_score_on_two_processes_equals_score_on_one(trials, capsys):
    status_one, one, err_one = _score_json([str(trials), "--jobs", "1"], capsys)
    status_two, two, err_two = _score_json([str(trials), "--jobs", "2"], capsys)
    assert status_one == status_two == 2  # the broken log makes the exit status say so
    assert [Path(r["log"]).name for r in two["logs"]] == ["t0.csv", "t1.csv", "t2.csv", "t3.csv"]
    assert _without_timing(two) == _without_timing(one)
    assert math.isfinite(two["mean"]["tuned"]["total_rmse_deg"])
    assert f"{trials / 't9-broken.csv'}" in err_two and _problems(err_two) == _problems(err_one)


def test_process_of_a_folder_on_two_processes_writes_the_same_files_in_the_same_order(
    trials, tmp_path, capsys
):
    runs = {}
    for jobs in ("1", "2"):
        out = tmp_path / f"out-{jobs}"
        status = main(["process", str(trials), "--out", str(out), "--json", "--jobs", jobs])
        captured = capsys.readouterr()
        runs[jobs] = (
            status,
            out,
            [json.loads(line)["input"] for line in captured.out.splitlines()],
            captured.err,
        )
    (status_one, out_one, order_one, _), (status_two, out_two, order_two, err_two) = (
        runs["1"],
        runs["2"],
    )
    assert status_one == status_two == 2
    assert order_two == order_one == [str(trials / f"t{n}.csv") for n in range(4)]
    for n in range(4):
        assert (out_two / f"t{n}-results.csv").read_bytes() == (
            out_one / f"t{n}-results.csv"
        ).read_bytes()
    assert "4 of 5 logs processed" in err_two and f"{trials / 't9-broken.csv'}" in err_two


def test_score_through_a_dask_cluster_of_two_workers_equals_the_local_run(trials, capsys):
    distributed = pytest.importorskip(
        "distributed", reason="the cluster extra (dask.distributed) is not installed"
    )
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=50,
    ) as cluster:
        status, clustered, _ = _score_json(
            [str(trials), "--cluster", cluster.scheduler_address], capsys
        )
    _, local, _ = _score_json([str(trials), "--jobs", "1"], capsys)
    assert status == 2 and _without_timing(clustered) == _without_timing(local)


def test_an_unreachable_cluster_is_a_clear_error(trials, capsys):
    pytest.importorskip(
        "distributed", reason="the cluster extra (dask.distributed) is not installed"
    )
    assert (
        main(
            [
                "score",
                str(trials / "t0.csv"),
                "--engines",
                "tuned",
                "--cluster",
                "tcp://127.0.0.1:9",
            ]
        )
        == 2
    )
    assert "--cluster tcp://127.0.0.1:9: cannot reach the scheduler" in capsys.readouterr().err


def test_report_of_a_folder_writes_a_page_a_log_on_two_processes(trials, tmp_path, capsys):
    out = tmp_path / "pages"
    assert main(["report", str(trials), "--out", str(out), "--no-scores", "--jobs", "2"]) == 2
    err = capsys.readouterr().err
    assert "4 of 5 logs reported" in err and f"{trials / 't9-broken.csv'}" in err
    pages = sorted(p.name for p in out.iterdir())
    assert pages == [f"t{n}-report.html" for n in range(4)]
    assert "t2.csv" in (out / "t2-report.html").read_text(encoding="utf-8")
