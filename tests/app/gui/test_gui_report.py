"""File → Save report…: the loaded log as one HTML page, with the engine and detector on screen."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory  # noqa: E402


def test_the_report_of_the_loaded_log_shows_what_the_window_shows(replay, sim_log, qtbot, tmp_path):
    window = replay(sim_log)
    assert window.exports.report_action.isEnabled()
    out = tmp_path / "figure8-report.html"
    with qtbot.waitSignal(window.exports.report_saved, timeout=120000) as saved:
        assert window.exports.save_report(str(out)) == out
    assert saved.args[0] == out and "Saved the report of figure8.csv" in window.banner.text()
    page = out.read_text()
    results = window.loaded.results
    assert (
        describe_trajectory(summarise_trajectory(results.time_s, results.pos_m, results.vel_mps))
        in page
    )
    assert "engine ins, offline, ZUPT (automatic detector)" in page  # the auto default…
    assert (
        "Detector chosen for this log" in page and "hand-held with rests" in page
    )  # … said, and why
    assert "csv-v1" in page and page.count("<svg") == 8 and "<tr><th>seed</th>" in page


def test_reports_belong_to_replays(make_window):
    window = make_window(start_live=False)
    assert (
        not window.exports.report_action.isEnabled()
        and window.exports.save_report("/tmp/never.html") is None
    )
