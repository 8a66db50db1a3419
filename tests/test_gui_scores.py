"""Replay → Score the engines…: every engine's figures on the loaded log or a range, as
``core.scoring`` computes them, and the chosen engine put on screen."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from core.fusion import ENGINES  # noqa: E402
from core.scoring import SCORE_COLUMNS, figure_text, score_engine  # noqa: E402


def _scores(window, qtbot):
    with qtbot.waitSignal(window.scores_shown, timeout=120000) as shown:
        window.score_action.trigger()
    return shown.args[0]


def test_every_engine_is_scored_on_the_log_and_the_chosen_one_is_used(replay, sim_log, qtbot):
    window = replay(sim_log)
    assert window.score_action.isEnabled()
    dialog = _scores(window, qtbot)
    loaded = window.loaded
    assert [s.engine for s in dialog.scores] == list(ENGINES)
    assert "figure8.csv, the whole log" in dialog.windowTitle() and "against the log's reference" in dialog.note.text()
    for name in ("tuned", "smooth"):
        expected = score_engine(loaded.block, name, loaded.profile, offline=True, zupt=loaded.zupt)
        for column in SCORE_COLUMNS[:8]:  # the speed differs run to run
            assert dialog.value(name, column.title) == figure_text(column.value(expected), column.digits)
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
    window.select_range(start + 2.0, start + 7.0)
    dialog = _scores(window, qtbot)
    assert f"figure8.csv, {start + 2.0:.1f}–{start + 7.0:.1f} s" in dialog.windowTitle()
    loaded = window.loaded
    index = (loaded.block.time_s >= start + 2.0) & (loaded.block.time_s <= start + 7.0)
    expected = score_engine(loaded.block.take(np.flatnonzero(index)), "tuned", loaded.profile, offline=True,
                            zupt=loaded.zupt)
    assert dialog.value("tuned", "total°") == figure_text(expected.total_rmse_deg, 2)
    assert dialog.value("tuned", "path m") == figure_text(expected.trajectory.path_m, 2)


def test_a_log_without_a_reference_gets_its_trajectories_and_no_best(replay, qtbot, tmp_path):
    from dataclasses import replace

    from core.logs import CsvV1Writer
    from core.simulator import simulate

    path = tmp_path / "walk.csv"
    with CsvV1Writer(path, {"device": "PhidgetSpatial 3/3/3 1056"}) as writer:
        writer.write(replace(simulate("walk", duration_s=15.0, seed=2), true_quat=None, true_pos_m=None, moving=None))
    window = replay(path)
    dialog = _scores(window, qtbot)
    assert "no reference" in dialog.note.text() and "loop-closure error" in dialog.note.text()
    assert all(dialog.value(s.engine, "total°") == "–" and float(dialog.value(s.engine, "path m")) > 1.0
               for s in dialog.scores)
    assert not any(dialog.is_best(s.engine, heading) for s in dialog.scores for heading in ("total°", "end→start m"))


def test_scoring_belongs_to_replays(make_window):
    window = make_window(start_live=False)
    assert not window.score_action.isEnabled()
