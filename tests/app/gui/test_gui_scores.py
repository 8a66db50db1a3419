"""Replay → Score the engines…: every engine's figures on the loaded log or a range, as
``imuscope.core.analysis.scoring`` computes them, and the chosen engine put on screen."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.fusion import ENGINES  # noqa: E402
from imuscope.core.analysis.scoring import SCORE_COLUMNS, figure_text, score_engine  # noqa: E402


def _scores(window, qtbot):
    with qtbot.waitSignal(window.scores.scores_shown, timeout=120000) as shown:
        window.scores.score_action.trigger()
    return shown.args[0]


def test_every_engine_is_scored_on_the_log_and_the_chosen_one_is_used(replay, sim_log, qtbot):
    window = replay(sim_log)
    assert window.scores.score_action.isEnabled()
    dialog = _scores(window, qtbot)
    loaded = window.loaded
    assert [s.engine for s in dialog.scores] == list(ENGINES)
    assert (
        "figure8.csv, the whole log" in dialog.windowTitle()
        and "against the log's reference" in dialog.note.text()
    )
    for name in ("tuned", "smooth"):
        expected = score_engine(loaded.block, name, loaded.profile, offline=True, zupt=loaded.zupt)
        for column in SCORE_COLUMNS[:8]:  # the speed differs run to run
            assert dialog.value(name, column.title) == figure_text(
                column.value(expected), column.digits
            )
    totals = {s.engine: s.total_rmse_deg for s in dialog.scores}
    best = min(totals, key=totals.get)
    assert dialog.is_best(best, "total°") and sum(dialog.is_best(n, "total°") for n in totals) == 1
    assert not any(dialog.is_best(n, "k samples/s") for n in totals)  # speed is not an error
    assert not any(dialog.is_best(n, "end→start m") for n in totals)  # nor is a figure-eight's end
    assert "loop-closure" in dialog.table.horizontalHeaderItem(7).toolTip()
    assert dialog.text.splitlines()[0] == "# figure8.csv, the whole log"

    # choosing an engine processes the log with it, as the engine box would
    dialog.table.selectRow([s.engine for s in dialog.scores].index("seed"))
    dialog.use_button.click()
    qtbot.waitUntil(lambda: window.loaded.engine == "seed", timeout=60000)
    assert window.settings.engine == "seed" and window.engine_box.currentData() == "seed"


def test_with_a_range_selected_the_range_is_scored_as_a_log_of_its_own(replay, sim_log, qtbot):
    window = replay(sim_log)
    start = window.clock.start_s
    window.range.select_range(start + 2.0, start + 7.0)
    dialog = _scores(window, qtbot)
    assert f"figure8.csv, {start + 2.0:.1f}–{start + 7.0:.1f} s" in dialog.windowTitle()
    loaded = window.loaded
    index = (loaded.block.time_s >= start + 2.0) & (loaded.block.time_s <= start + 7.0)
    expected = score_engine(
        loaded.block.take(np.flatnonzero(index)),
        "tuned",
        loaded.profile,
        offline=True,
        zupt=loaded.zupt,
    )
    assert dialog.value("tuned", "total°") == figure_text(expected.total_rmse_deg, 2)
    assert dialog.value("tuned", "path m") == figure_text(expected.trajectory.path_m, 2)


def test_a_log_without_a_reference_gets_its_trajectories_and_no_best(replay, qtbot, tmp_path):
    from dataclasses import replace

    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.simulator import simulate

    path = tmp_path / "walk.csv"
    with CsvV1Writer(path, {"device": "PhidgetSpatial 3/3/3 1056"}) as writer:
        writer.write(
            replace(
                simulate("walk", duration_s=15.0, seed=2),
                true_quat=None,
                true_pos_m=None,
                moving=None,
            )
        )
    window = replay(path)
    dialog = _scores(window, qtbot)
    assert "no reference" in dialog.note.text() and "loop-closure error" in dialog.note.text()
    assert all(
        dialog.value(s.engine, "total°") == "–" and float(dialog.value(s.engine, "path m")) > 1.0
        for s in dialog.scores
    )
    assert not any(
        dialog.is_best(s.engine, heading)
        for s in dialog.scores
        for heading in ("total°", "end→start m")
    )


def test_scoring_belongs_to_replays(make_window):
    window = make_window(start_live=False)
    assert not window.scores.score_action.isEnabled()


def test_every_listed_log_is_scored_with_each_engines_mean_and_each_logs_own_table(
    make_window, qtbot, tmp_path
):
    from imuscope.core.logs import open_log
    from imuscope.core.analysis.scoring import score_engines
    from tests.support.recordings import simulated_log

    logs = [simulated_log(tmp_path / f"trial{k}.csv", "figure8", 8.0, seed=k) for k in (1, 2)]
    bad = tmp_path / "trial3.csv"
    bad.write_text(
        "# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n0.004,0,0,1\n"
    )  # no gyroscope
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(p) for p in (*logs, bad)])
    assert window.replay.log_choice.count() == 3
    with qtbot.waitSignal(window.scores.scores_shown, timeout=240000) as shown:
        window.scores.score_logs_action.trigger()
    dialog = shown.args[0]
    assert "the mean of 2 logs" in dialog.windowTitle() and "Not scored: " in dialog.note.text()
    assert (
        "trial3.csv" in dialog.note.text()
        and "needs gyroscope and accelerometer" in dialog.note.text()
    )
    assert [dialog.page_box.itemText(i) for i in range(dialog.page_box.count())] == [
        "the mean of 2 logs",
        "trial1.csv",
        "trial2.csv",
    ]
    loaded = window.loaded
    per_log = []
    for path in logs:
        block = open_log(path).read_all()
        per_log.append(
            {
                s.engine: s
                for s in score_engines(
                    block, ["tuned", "smooth"], loaded.profile, offline=True, zupt=loaded.zupt
                )
            }
        )
    for name in ("tuned", "smooth"):  # the mean row: the mean of each log's own figure
        for heading, value in (
            ("total°", lambda s: s.total_rmse_deg),
            ("pos end m", lambda s: s.position_final_m),
            ("end→start m", lambda s: s.trajectory.end_to_start_m),
        ):
            digits = next(c.digits for c in SCORE_COLUMNS if c.title == heading)
            expected = np.mean([value(scores[name]) for scores in per_log])
            assert dialog.value(name, heading) == figure_text(expected, digits)
    dialog.show_page(2)  # trial2.csv's own table
    assert dialog.value("tuned", "total°") == figure_text(per_log[1]["tuned"].total_rmse_deg, 2)
    assert dialog.text.splitlines()[0] == "# trial2.csv"
    dialog.table.selectRow([s.engine for s in dialog.scores].index("vqf"))
    dialog.use_button.click()  # a log's row is put in force like a mean row
    qtbot.waitUntil(lambda: window.loaded.engine == "vqf", timeout=60000)


def test_the_listed_logs_are_scored_on_every_core_as_one_after_another_and_can_be_cancelled(
    qtbot, tmp_path
):
    """ScoreLogsJob hands the logs to a process pool (imuscope.core.batch): the same scores as one process,
    progress as they finish, and a cancel ends it without a result."""
    from imuscope.app.gui.workers import ScoreLogsJob
    from tests.support.recordings import simulated_log

    logs = [simulated_log(tmp_path / f"trial{k}.csv", "figure8", 6.0, seed=k) for k in (1, 2, 3)]
    results = {}
    for jobs in (1, 2):
        job = ScoreLogsJob(logs, ["tuned", "seed"], zupt=True, zupt_preset="hand", jobs=jobs)
        progress = []
        job.signals.progress.connect(lambda _job, fraction, text: progress.append(fraction))
        with qtbot.waitSignal(job.signals.finished, timeout=240000) as finished:
            job.start()
        job.join(30)
        per_log, problems = finished.args[1]
        assert problems == [] and [path.name for path, _ in per_log] == [
            "trial1.csv",
            "trial2.csv",
            "trial3.csv",
        ]
        results[jobs] = [
            [(s.engine, s.total_rmse_deg, s.position_final_m) for s in scores]
            for _, scores in per_log
        ]
        qtbot.waitUntil(lambda: progress and progress[-1] == 1.0, timeout=10000)
    assert results[2] == results[1]  # bit for bit

    many = [simulated_log(tmp_path / f"long{k}.csv", "walk", 20.0, seed=k) for k in range(8)]
    job = ScoreLogsJob(many, ["tuned", "smooth", "seed"], zupt=True, zupt_preset="hand", jobs=2)
    finished = []
    job.signals.finished.connect(lambda *args: finished.append(args))
    with qtbot.waitSignal(job.signals.progress, timeout=120000):
        job.start()
    job.cancel()
    job.join(120)
    assert not job.running() and finished == []
