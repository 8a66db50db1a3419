"""View → Plots: the user picks the plots; the others leave the panel and cost nothing."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.session.plot_table import PLOTS  # noqa: E402

ALL = [spec.key for spec in PLOTS]


def _height(window, key: str) -> float:
    return window.plots.plots[key].getViewBox().height()


def _bottom_axis_shown(window, key: str) -> bool:
    return window.plots.plots[key].getAxis("bottom").isVisible()


def test_hiding_plots_gives_the_rest_the_room_and_is_remembered(
    replay, make_window, qtbot, sim_log
):
    window = replay(sim_log)
    assert window.plots.shown_keys == ALL
    before = _height(window, "pos")
    for key in ALL:
        if key not in ("pos", "vel", "flags"):
            window.plot_choice.plot_actions[key].trigger()  # uncheck, as a click in the menu does
    assert window.plots.shown_keys == ["vel", "pos", "flags"]
    qtbot.waitUntil(lambda: _height(window, "pos") > 2 * before, timeout=3000)
    assert window.plots.plots["acc"].scene() is None  # out of the scene: never painted
    assert _bottom_axis_shown(window, "flags") and not _bottom_axis_shown(window, "pos")
    assert window.settings.hidden_plots == [
        key for key in ALL if key not in ("vel", "pos", "flags")
    ]

    # the last plot shown cannot be hidden
    window.plot_choice.plot_actions["flags"].trigger()
    window.plot_choice.plot_actions["vel"].trigger()
    window.plot_choice.plot_actions["pos"].trigger()
    assert window.plots.shown_keys == ["pos"] and window.plot_choice.plot_actions["pos"].isChecked()
    assert _bottom_axis_shown(window, "pos")  # without lanes, the last row carries the time axis

    # a plot shown again on a replay gets the log's curves and its readout
    window.plot_choice.plot_actions["gyro"].trigger()
    qtbot.waitUntil(lambda: len(window.plots.items["gyro"].x) > 10, timeout=3000)
    assert window.plots.readouts["gyro"].toPlainText().startswith("x ")
    window.close()

    again = make_window(start_live=False)
    assert again.plots.shown_keys == ["gyro", "pos"]
    assert [
        key for key, action in again.plot_choice.plot_actions.items() if action.isChecked()
    ] == ["gyro", "pos"]
    menu_show_all = [
        a
        for a in again.findChildren(type(again.plot_choice.plot_actions["gyro"]))
        if a.text() == "Show all"
    ]
    menu_show_all[0].trigger()
    assert again.plots.wanted_keys == ALL and again.settings.hidden_plots == []
    assert again.plots.shown_keys == [
        key for key in ALL if key != "truth"
    ]  # no log with a truth yet


def test_live_a_hidden_plot_is_never_redrawn(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=rotate&realtime=1&seed=2")
    window.plot_choice.show_plots(["acc", "gyro"])
    window.plots.items["mag"].set_curves(
        window.plots.items["mag"].x[:0], [window.plots.items["mag"].x[:0]] * 7, 0, 0
    )
    count = window.plot_buffer.count
    qtbot.waitUntil(lambda: window.plot_buffer.count > count + 250, timeout=20000)
    assert len(window.plots.items["gyro"].x) > 10 and len(window.plots.items["acc"].x) > 10
    assert len(window.plots.items["mag"].x) == 0
    assert _bottom_axis_shown(window, "acc") and _bottom_axis_shown(
        window, "gyro"
    )  # one row: both carry it
