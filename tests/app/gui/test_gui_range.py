"""A time range of a replayed log: marked at the cursor or dragged, its statistics checked
against the log's own samples and results, copied, and cut out as a log that replays."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")
from imuscope.core.session.plot_table import Channel, PlotSpec  # noqa: E402
from imuscope.core.session.range_stats import (
    channel_statistics,  # noqa: E402
    range_slice,  # noqa: E402
    significant,  # noqa: E402
    stats_table_text,  # noqa: E402
)
from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory  # noqa: E402


# --- the statistics ----------------------------------------------------------------------------
def test_a_range_holds_the_samples_from_its_start_to_its_end_inclusive():
    t = np.arange(10) * 0.5
    assert range_slice(t, 1.0, 2.0) == slice(2, 5)
    assert range_slice(t, 2.0, 1.0) == slice(2, 5)  # either order
    assert range_slice(t, 1.1, 1.2) == slice(3, 3)  # between two samples: none
    assert range_slice(t, -5.0, 50.0) == slice(0, 10)


def test_the_statistics_of_each_channel_skip_missing_values_and_constant_reference_lines():
    spec = PlotSpec(
        "speed",
        "Speed",
        "m/s",
        (
            Channel("v", "v", "#fff"),
            Channel("limit", "limit", "#fff", dashed=True, statistics=False),
        ),
    )
    lanes = PlotSpec("flags", "Flags", "", (Channel("moving", "moving", "#fff"),), lanes=True)
    columns = {
        "v": np.array([9.0, 1.0, np.nan, 2.0, 4.0, 9.0]),
        "limit": np.full(6, 3.0),
        "moving": np.array([0.0, 1.0, 1.0, 0.0, 1.0, np.nan]),
    }
    rows = channel_statistics(columns.__getitem__, slice(1, 6), (spec, lanes))
    assert [(r.plot, r.channel) for r in rows] == [("Speed", "v"), ("Flags", "moving")]
    v, moving = rows
    assert (v.count, v.mean, v.minimum, v.maximum, v.change) == (4, 4.0, 1.0, 9.0, 8.0)
    assert v.rms == pytest.approx(np.sqrt((1 + 4 + 16 + 81) / 4))
    assert v.sd == pytest.approx(np.std([1.0, 2.0, 4.0, 9.0], ddof=1))
    assert moving.flag and moving.count == 4 and moving.share == 0.75
    empty = channel_statistics(
        {"v": np.full(3, np.nan), "limit": np.zeros(3)}.__getitem__, slice(0, 3), (spec,)
    )[0]
    assert empty.count == 0 and math.isnan(empty.mean)
    text = stats_table_text(rows, 0.5, 2.5, 5).splitlines()
    assert text[0] == "# range 0.500000 s to 2.500000 s, 5 samples"
    assert text[2].split("\t") == ["Speed", "v", "m/s", "4", "3.559", "5.05", "1", "9", "8", ""]
    assert text[3].split("\t")[-1] == "0.75"


def test_numbers_in_the_table_have_four_significant_digits():
    assert significant(0.000280123) == "0.0002801"
    assert significant(-37.66) == "-37.66"
    assert significant(-0.00001, 1) == "-1e-05"
    assert significant(math.nan) == "–"


# --- in the window -----------------------------------------------------------------------------
def _row(window, plot_prefix: str, channel: str) -> list[str]:
    table = window.range.range_panel.table
    for r in range(table.rowCount()):
        if table.item(r, 0).text().startswith(plot_prefix) and table.item(r, 1).text() == channel:
            return [table.item(r, c).text() for c in range(table.columnCount())]
    raise AssertionError(f"no row {plot_prefix} / {channel}")


@pytest.mark.gui
def test_a_range_marked_at_the_cursor_lists_each_channels_statistics(replay, qtbot, sim_log):
    window = replay(sim_log)
    block, results = window.loaded.block, window.loaded.results
    assert (
        not window.range.range_panel.isVisible()
        and not window.range.export_range_action.isEnabled()
    )
    start = window.clock.start_s
    window.replay.seek(start + 2.0)
    window.range.mark_start_action.trigger()  # "[": from here to the end
    assert window.plots.selected_range == pytest.approx(
        (start + 2.0, window.clock.stop_s), abs=0.005
    )
    window.replay.seek(start + 6.0)
    window.range.mark_end_action.trigger()  # "]"
    chosen = window.plots.selected_range
    assert chosen == pytest.approx((start + 2.0, start + 6.0), abs=0.005)
    assert window.range.range_panel.isVisible() and window.range.export_range_action.isEnabled()
    assert all(
        region.isVisible() and region.getRegion() == pytest.approx(chosen)
        for region in window.plots.regions
    )

    def check(lo_s, hi_s):
        index = (block.time_s >= lo_s) & (block.time_s <= hi_s)
        gyro_z = block.gyro_dps[index, 2]
        mean, sd, _, low, high = _row(window, "Gyroscope", "z")[2:7]
        assert (mean, sd, low, high) == (
            significant(gyro_z.mean()),
            significant(gyro_z.std(ddof=1)),
            significant(gyro_z.min()),
            significant(gyro_z.max()),
        )
        east = results.pos_m[index, 0]
        assert _row(window, "Position", "E")[7] == significant(east[-1] - east[0])  # displacement
        assert f"{np.count_nonzero(index):,} samples" in window.range.range_panel.summary.text()
        # the range's path: the positions on screen from its first sample to its last
        trajectory = describe_trajectory(
            summarise_trajectory(
                results.time_s[index], results.pos_m[index], results.vel_mps[index]
            )
        )
        assert (
            trajectory.startswith("path ")
            and f"Trajectory: {trajectory}" in window.range.range_panel.summary.text()
        )

    check(*window.plots.selected_range)

    # dragging the range in one plot moves it in every plot; the statistics follow
    window.plots.regions[3].setRegion((start + 3.0, start + 5.0))
    qtbot.waitUntil(
        lambda: (
            "→" in window.range.range_panel.summary.text()
            and window.range.range_panel.summary.text().startswith(f"{start + 3.0:.3f} s")
        ),
        timeout=3000,
    )
    assert all(
        region.getRegion() == pytest.approx((start + 3.0, start + 5.0))
        for region in window.plots.regions
    )
    check(start + 3.0, start + 5.0)

    window.range.range_panel.copy_button.click()
    from pyqtgraph.Qt import QtWidgets

    copied = QtWidgets.QApplication.clipboard().text()
    assert copied.startswith(f"# range {start + 3.0:.6f} s to {start + 5.0:.6f} s")
    assert copied == window.range.range_panel.text
    assert copied.splitlines()[1].startswith("# trajectory: path ")

    window.range.clear_range_action.trigger()  # Escape
    assert window.plots.selected_range is None
    assert not any(region.isVisible() for region in window.plots.regions)
    assert (
        window.range.range_panel.table.rowCount() == 0
        and not window.range.export_range_action.isEnabled()
    )
    assert not window.range.range_panel.isVisible()


@pytest.mark.gui
def test_a_range_cut_out_as_a_log_holds_exactly_its_samples_and_the_sources_header(
    replay, qtbot, sim_log, tmp_path
):
    from imuscope.core.logs import open_log

    window = replay(sim_log)
    block = window.loaded.block
    start = window.clock.start_s
    window.range.select_range(start + 4.0, start + 7.5)
    out = tmp_path / "cut" / "figure8-part.csv"
    out.parent.mkdir()
    with qtbot.waitSignal(window.range.range_exported, timeout=30000):
        assert window.range.export_range_log(str(out)) == out
    assert sorted(p.name for p in out.parent.iterdir()) == [
        "figure8-part.csv"
    ]  # no partial file left

    reader = open_log(out)
    cut = reader.read_all()
    index = (block.time_s >= start + 4.0) & (block.time_s <= start + 7.5)
    assert len(cut) == np.count_nonzero(index)
    np.testing.assert_allclose(cut.time_s, block.time_s[index], atol=1e-6)
    np.testing.assert_allclose(cut.acc_g, block.acc_g[index], atol=1e-6)
    np.testing.assert_allclose(cut.gyro_dps, block.gyro_dps[index], atol=1e-6)
    np.testing.assert_array_equal(cut.mag_valid, block.mag_valid[index])
    assert reader.header["serial"] == "SIM-1056"
    assert reader.header["cut_from"] == sim_log.name
    assert reader.header["cut_range_s"] == f"{start + 4.0:.6f} to {start + 7.5:.6f}"

    # the cut replays like any log, and a new log forgets the old range
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([out])
    assert window.plots.selected_range is None and not window.range.export_range_action.isEnabled()
    assert window.clock.stop_s - window.clock.start_s == pytest.approx(3.5, abs=0.01)


@pytest.mark.gui
def test_a_ranges_results_are_the_whole_logs_rows_of_it_and_zoom_shows_it(
    replay, qtbot, sim_log, tmp_path
):
    window = replay(sim_log)
    start = window.clock.start_s
    window.range.select_range(start + 4.0, start + 7.5)
    window.range.zoom_range_action.trigger()
    low, high = window.plots.x_window()
    assert (low, high) == pytest.approx((start + 4.0 - 0.175, start + 7.5 + 0.175), abs=1e-6)
    whole, part = tmp_path / "whole.csv", tmp_path / "part.csv"
    for path, export in (
        (whole, window.exports.export_results_csv),
        (part, window.range.export_range_results),
    ):
        with qtbot.waitSignal(window.exports.results_exported, timeout=30000):
            assert export(str(path)) == path
    whole_lines, part_lines = whole.read_text().splitlines(), part.read_text().splitlines()
    assert part_lines[0] == whole_lines[0]  # the same columns, diagnostics included
    times = np.array([float(line.split(",")[0]) for line in whole_lines[1:]])
    inside = np.flatnonzero((times >= start + 4.0 - 1e-9) & (times <= start + 7.5 + 1e-9))
    # exactly the whole export's rows of the range, byte for byte
    assert part_lines[1:] == [whole_lines[1 + i] for i in inside]


@pytest.mark.gui
def test_an_export_into_a_path_that_cannot_be_a_folder_names_the_chosen_file(
    replay, qtbot, sim_log, tmp_path
):
    window = replay(sim_log)
    window.range.select_range(window.clock.start_s + 1.0, window.clock.start_s + 2.0)
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    window.range.export_range_log(str(blocker / "part.csv"))
    qtbot.waitUntil(
        lambda: window.banner.isVisible() and "Cannot export the range" in window.banner.text(),
        timeout=10000,
    )
    assert (
        str(blocker / "part.csv") in window.banner.text()
        and "Not a directory" in window.banner.text()
    )
    assert window.plots.selected_range is not None
    # the results export, written the same way, names the chosen file too (not its temporary)
    window.exports.export_results_csv(str(blocker / "results.csv"))
    qtbot.waitUntil(lambda: "Cannot export the results" in window.banner.text(), timeout=10000)
    assert str(blocker / "results.csv") in window.banner.text()


@pytest.mark.gui
def test_ranges_belong_to_replays(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=rest&realtime=1&seed=1")
    qtbot.waitUntil(lambda: window.plot_buffer.count > 10, timeout=20000)
    window.range.mark_start_action.trigger()
    window.range.select_visible_range()
    assert window.plots.selected_range is None and not window.range.range_panel.isVisible()


@pytest.mark.gui
def test_selecting_a_range_changes_nothing_in_the_plots_outside_it(replay, qtbot, sim_log):
    """The range shades its own span only (a brush it left behind once filled every curve)."""
    from pyqtgraph.Qt import QtCore

    window = replay(sim_log)
    start = window.clock.start_s
    window.plots.set_x_window(start, start + 10.0)
    window.replay.seek(start + 9.0)
    qtbot.wait(300)
    before = window.plots.grab().toImage()
    window.range.select_range(start + 4.0, start + 5.0)
    qtbot.wait(300)
    after = window.plots.grab().toImage()
    assert before.size() == after.size()

    plot = window.plots.plots["pos"]

    def panel_x(t_s: float) -> int:
        scene_point = plot.getViewBox().mapViewToScene(QtCore.QPointF(t_s, 0.0))
        return window.plots.mapFromScene(scene_point).x()

    top = window.plots.mapFromScene(plot.getViewBox().sceneBoundingRect().topLeft()).y()
    bottom = window.plots.mapFromScene(plot.getViewBox().sceneBoundingRect().bottomLeft()).y()
    left, right = panel_x(start + 4.0) - 3, panel_x(start + 5.0) + 3
    inside = outside = 0
    for y in range(top + 2, bottom - 2, 2):
        for x in range(panel_x(start + 0.5), panel_x(start + 8.5), 2):
            changed = before.pixel(x, y) != after.pixel(x, y)
            if left <= x <= right:
                inside += changed
            else:
                outside += changed
    assert inside > 100  # the range is shaded
    assert outside == 0


def test_the_spread_of_a_large_steady_value_is_exact():
    # an accelerometer at rest: 1 g with 0.3 mg of noise (a one-pass Σx² − n·mean² would cancel)
    values = 1.0 + 3e-4 * np.random.default_rng(5).standard_normal(200_000)
    spec = PlotSpec("acc", "Accelerometer", "g", (Channel("z", "z", "#fff"),))
    [row] = channel_statistics({"z": values}.__getitem__, slice(None), (spec,))
    assert row.sd == pytest.approx(np.std(values, ddof=1), rel=1e-9)
    assert row.mean == pytest.approx(np.mean(values), rel=1e-12)


def test_a_range_of_a_foot_mounted_walk_gives_its_gait(make_window, qtbot, tmp_path):
    from tests.support.recordings import simulated_log

    log = simulated_log(tmp_path / "walk.csv", "walk", 12.0, seed=2)  # 1.4 m strides every 1.1 s
    window = make_window(start_live=False)
    window.set_zupt_preset("foot")
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(log)])
    window.range.select_range(window.clock.start_s + 2.0, window.clock.start_s + 9.0)
    summary = window.range.range_panel.summary.text()
    assert "\nGait: " in summary and " m a stride" in summary
    strides = int(summary.split("Gait: ")[1].split(" strides")[0])
    assert 4 <= strides <= 7  # 7 s of a stride every 1.1 s
    length = float(summary.split(" m a stride")[0].rsplit(" ", 1)[1])
    assert length == pytest.approx(1.4, abs=0.02)  # the simulated stride
    window.range.select_range(
        window.clock.start_s, window.clock.start_s + 1.5
    )  # standing still first
    assert "Gait" not in window.range.range_panel.summary.text()


@pytest.mark.gui
def test_no_export_of_the_window_replaces_the_log_it_comes_from(replay, qtbot, sim_log, tmp_path):
    import shutil

    log = tmp_path / "walk.csv"
    shutil.copy(sim_log, log)
    (tmp_path / "same.csv").symlink_to(log)  # another spelling of the same file
    before = log.read_bytes()
    window = replay(str(log))
    window.range.select_range(window.clock.start_s + 1.0, window.clock.start_s + 2.0)
    window.range.export_range_log(str(tmp_path / "same.csv"))
    qtbot.waitUntil(
        lambda: window.banner.isVisible() and "Cannot export the range" in window.banner.text(),
        timeout=10000,
    )
    window.exports.export_results_csv(str(log))
    qtbot.waitUntil(lambda: "Cannot export the results" in window.banner.text(), timeout=10000)
    window.exports.save_report(str(tmp_path / "same.csv"))
    qtbot.waitUntil(lambda: "Cannot save the report" in window.banner.text(), timeout=30000)
    assert log.read_bytes() == before and (tmp_path / "same.csv").is_symlink()
