"""View → Plots → New plot…: a plot of one's own draws the channels chosen from the others, reads
them out, is listed in a range's statistics, fits the panel, is remembered and can be removed."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.session.plot_table import custom_plot_spec  # noqa: E402
from imuscope.app.settings import load_settings  # noqa: E402

KEY = "custom:Yaw and its rate"


def _new_plot(window, title, columns):
    dialog = window.plot_choice.new_plot()
    dialog.choose(title, columns)
    dialog.accept()
    return dialog


def _range_row(window, plot: str, channel: str) -> list[str]:
    table = window.range.range_panel.table
    for r in range(table.rowCount()):
        if table.item(r, 0).text().startswith(plot) and table.item(r, 1).text() == channel:
            return [table.item(r, c).text() for c in range(2, table.columnCount())]
    raise AssertionError(f"no row {plot} / {channel}")


def test_the_spec_names_each_channel_after_its_source_and_keeps_a_shared_unit():
    spec = custom_plot_spec("  Yaw   and its rate ", ["yaw_deg", "gyro_dps_z", "no_such_column"])
    assert spec.key == KEY and spec.title == "Yaw and its rate"
    assert [(c.label, c.column) for c in spec.channels] == [
        ("yaw", "yaw_deg"),
        ("gyro z", "gyro_dps_z"),
    ]
    assert spec.unit == "" and len({c.colour for c in spec.channels}) == 2  # ° and °/s: no one unit
    assert custom_plot_spec("Rates", ["gyro_dps_x", "gyro_bias_dps_x"]).unit == "°/s"
    assert custom_plot_spec("Errors", ["err_total_deg"]).needs_truth
    with pytest.raises(ValueError, match="none of its channels is known"):
        custom_plot_spec("Nothing", ["no_such_column"])
    with pytest.raises(ValueError, match="needs a title"):
        custom_plot_spec("  ", ["yaw_deg"])


def test_a_new_plot_draws_reads_out_and_lists_its_channels(replay, sim_log, qtbot):
    window = replay(sim_log)
    _new_plot(window, "Yaw and its rate", ["gyro_dps_z", "yaw_deg"])
    assert KEY in window.plots.shown_keys and window.plot_choice.plot_actions[KEY].isChecked()
    columns = window.session.replay_columns
    start = window.clock.start_s
    window.replay.seek(start + 5.0)
    qtbot.waitUntil(lambda: len(window.plots.items[KEY].x) > 0, timeout=5000)
    curves = window.plots.items[KEY]
    for drawn, name in zip(
        curves.columns, ("gyro_dps_z", "yaw_deg")
    ):  # decimated: within the data's span
        finite = drawn[np.isfinite(drawn)]
        assert (
            finite.size
            and finite.min() >= np.nanmin(columns[name])
            and finite.max() <= np.nanmax(columns[name])
        )
    readout = window.plots.readouts[KEY].toPlainText()
    index = int(np.searchsorted(window.loaded.block.time_s, window.plots.cursor_time_s))
    assert readout.startswith("gyro z ") and " yaw " in readout
    assert f"{columns['yaw_deg'][index]:.1f}"[:3] in readout

    window.range.select_range(start + 2.0, start + 7.0)
    assert _range_row(window, "Yaw and its rate", "yaw") == _range_row(window, "Euler ZYX", "yaw")
    assert _range_row(window, "Yaw and its rate", "gyro z") == _range_row(window, "Gyroscope", "z")

    window.plot_choice.show_plots(
        [key for key in window.plots.wanted_keys if key != KEY]
    )  # hidden: off the range table
    with pytest.raises(AssertionError):
        _range_row(window, "Yaw and its rate", "yaw")


def test_the_panel_keeps_its_width_with_a_plot_added(replay, sim_log, qtbot):
    window = replay(sim_log)
    _new_plot(window, "Yaw and its rate", ["gyro_dps_z", "yaw_deg"])
    qtbot.wait(200)
    assert window.plots.ci.geometry().width() <= window.plots.width() + 0.5
    left, right = window.plots.x_window()
    assert right > left + 1.0 and window.plots.plots[KEY].viewRange()[0] == pytest.approx(
        [left, right]
    )


def test_the_dialog_asks_for_a_title_a_new_name_and_a_channel(replay, sim_log):
    window = replay(sim_log)
    for title, columns, problem in (
        ("", ["yaw_deg"], "Give the plot a title."),
        ("gyroscope", ["yaw_deg"], "A plot is already called 'gyroscope'."),
        ("Empty", [], "Tick at least one channel."),
    ):
        dialog = window.plot_choice.new_plot()
        dialog.choose(title, columns)
        dialog.accept()
        assert dialog.message.text() == problem and dialog.isVisible()
        dialog.reject()
    assert not any(key.startswith("custom:") for key in window.plots.plots)


def test_plots_of_ones_own_are_remembered_and_removed(make_window, replay, sim_log, qtbot):
    window = replay(sim_log)
    _new_plot(window, "Yaw and its rate", ["gyro_dps_z", "yaw_deg"])
    assert window.settings.custom_plots == [
        {"title": "Yaw and its rate", "columns": ["gyro_dps_z", "yaw_deg"]}
    ]
    window.close()
    assert load_settings().custom_plots == window.settings.custom_plots

    again = make_window(start_live=False)
    assert KEY in again.plots.shown_keys
    remove = next(a for a in again.plot_choice.menu.actions() if a.text() == "Remove plot").menu()
    assert [a.text() for a in remove.actions()] == ["Yaw and its rate"]
    remove.actions()[0].trigger()
    assert KEY not in again.plots.plots and KEY not in again.plot_choice.plot_actions
    assert again.settings.custom_plots == []
    assert not any(a.text() == "Remove plot" for a in again.plot_choice.menu.actions())


def test_a_plot_of_ones_own_scrolls_live(make_window, qtbot):
    window = make_window()
    qtbot.waitUntil(lambda: window.mode == "live", timeout=20000)
    window.plot_choice.add_custom_plot("Rates", ["gyro_dps_x", "gyro_bias_dps_x"])
    qtbot.waitUntil(lambda: len(window.plots.items["custom:Rates"].x) > 10, timeout=20000)
    assert (
        window.plots.items["custom:Rates"].x[-1] <= 0.0
    )  # live: time relative to the newest sample
