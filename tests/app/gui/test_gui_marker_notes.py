"""Markers with notes in the window: Shift+M while recording asks for a note, the plots and the
Markers dialog show it, a replay adds, notes and removes markers (saved beside the log, which is
never rewritten), and a damaged markers file is named and left alone."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from tests.support.recordings import marked_recording  # noqa: E402


def _labels(window, key="acc"):
    return [
        line.label.textItem.toPlainText()
        for plot_key, line, _ in window.plots._marker_lines
        if plot_key == key
    ]


def _marked_log(path, presses=(30, 200, 400)):
    """A 2 s simulated recording (with its truth) with a marker before each sample index in ``presses``."""
    return marked_recording(path, "walk", 2.0, seed=3, presses=presses, truth=True)


def _open(window, qtbot, path):
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(path)])


def test_a_note_given_while_recording_shows_live_in_the_dialog_and_on_replay(
    make_window, qtbot, tmp_path
):
    from imuscope.core.logs.markers import sidecar_path

    window = make_window(device_url="sim://?scenario=walk&realtime=1&seed=4")
    assert not window.markers.marker_note_action.isEnabled()
    path = window.recording.record_to(tmp_path / "noted.csv")
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > 100, timeout=20000)
    window.markers.marker_note_action.trigger()  # Shift+M: the marker is set at once, the note asked for
    assert "Marker 1 set" in window.statusBar().currentMessage()
    dialog = window.markers.note_dialog
    assert dialog.isVisible() and "marker 1" in dialog.labelText()
    qtbot.wait(300)  # the device goes on while the question is open
    dialog.setTextValue("left foot down")
    dialog.accept()
    assert "1 left foot down" in _labels(window)
    window.markers.marker_action.trigger()  # M: a marker without a note
    markers = window.markers.show_markers()
    assert [markers.table.item(row, 2).text() for row in range(markers.table.rowCount())] == [
        "left foot down",
        "",
    ]
    assert not markers.go_button.isEnabled() and not markers.add_button.isEnabled()
    markers.table.item(1, 2).setText("turn")  # a note typed into the dialog's cell
    assert window.live.recorder.marker_note(2) == "turn" and "2 turn" in _labels(window)
    qtbot.waitUntil(lambda: sidecar_path(path).exists(), timeout=5000)
    window.recording.stop_recording()
    assert json.loads(sidecar_path(path).read_text())["markers"][0]["note"] == "left foot down"

    _open(window, qtbot, path)
    assert _labels(window) == ["1 left foot down", "2 turn"]
    assert [markers.table.item(row, 2).text() for row in range(2)] == ["left foot down", "turn"]
    assert markers.go_button.isEnabled() and markers.add_button.isEnabled()


def test_on_replay_markers_are_added_noted_and_removed_beside_the_log(make_window, qtbot, tmp_path):
    from pyqtgraph.Qt import QtCore

    from imuscope.core.logs.markers import sidecar_path

    path = _marked_log(tmp_path / "walk.csv")
    log_bytes = path.read_bytes()
    window = make_window(start_live=False)
    _open(window, qtbot, path)
    times = list(window.markers._marker_times)
    assert _labels(window) == ["1", "2", "3"]
    window.replay.seek(1.0)
    window.markers.marker_action.trigger()  # M on replay: at the cursor
    assert "Marker 4 added at 1.000 s" in window.statusBar().currentMessage()
    window.replay.seek(0.1)
    window.markers.marker_note_action.trigger()  # Shift+M: at the cursor, with a note
    window.markers.note_dialog.setTextValue("heel strike")
    window.markers.note_dialog.accept()
    dialog = window.markers.show_markers()
    rows = [
        [dialog.table.item(r, c).text() for c in range(4)] for r in range(dialog.table.rowCount())
    ]
    assert [row[0] for row in rows] == ["5", "1", "2", "4", "3"]  # in time order
    assert rows[0][2:] == ["heel strike", "added"] and rows[1][3] == "log"
    dialog.table.item(2, 2).setText("second marker")  # marker 2's note
    dialog.table.selectRow(1)
    dialog.table.setFocus()
    qtbot.keyClick(
        dialog.table, QtCore.Qt.Key.Key_Delete
    )  # marker 1, recorded: hidden, the log keeps it
    assert _labels(window) == ["5 heel strike", "2 second marker", "4", "3"]
    assert path.read_bytes() == log_bytes
    document = json.loads(sidecar_path(path).read_text())
    assert document["removed"] == [1]
    assert {entry["number"]: entry["note"] for entry in document["markers"]} == {
        2: "second marker",
        4: "",
        5: "heel strike",
    }

    dialog.table.selectRow(2)  # marker 4 at 1.000 s (rows now: 5, 2, 4, 3)
    dialog.go_button.click()
    assert window.clock.position_s == pytest.approx(1.0, abs=0.005)
    window.replay.seek(window.clock.start_s)
    window.markers.next_marker_action.trigger()  # N reaches the added markers too
    assert window.clock.position_s == pytest.approx(0.1, abs=0.005)

    window.close()
    window = make_window(start_live=False)  # another day: the notes come back from the file
    _open(window, qtbot, path)
    assert _labels(window) == ["5 heel strike", "2 second marker", "4", "3"]
    assert np.isin(np.round(times[1:], 6), np.round(window.markers._marker_times, 6)).all()
    info = window.device_tools.show_information()  # Device → Information…: a row per marker
    assert (
        info.value("markers") == "4"
        and info.value("marker list", "marker 5") == "0.100 s · heel strike (added)"
    )
    assert info.value("marker list", "marker 2") == f"{times[1]:.3f} s · second marker"
    info.close()


def test_a_damaged_markers_file_is_named_and_never_overwritten(make_window, qtbot, tmp_path):
    from imuscope.core.logs.markers import sidecar_path

    path = _marked_log(tmp_path / "walk.csv")
    sidecar_path(path).write_text(
        '{"imuscope_markers": 1, "markers": [{"number": "two"}]}', encoding="utf-8"
    )
    window = make_window(start_live=False)
    _open(window, qtbot, path)
    assert window.banner.isVisible() and "walk.csv.markers.json" in window.banner.label.text()
    assert "'number' must be a whole number" in window.banner.label.text()
    assert _labels(window) == ["1", "2", "3"]  # the recorded markers still show
    window.markers.marker_action.trigger()
    assert "damaged" in window.banner.label.text() and _labels(window) == ["1", "2", "3"]
    dialog = window.markers.show_markers()
    assert not dialog.add_button.isEnabled() and not dialog.remove_button.isEnabled()
    assert not dialog.table.item(0, 2).flags() & dialog.table.item(0, 2).flags().ItemIsEditable
    assert (
        sidecar_path(path).read_text(encoding="utf-8")
        == '{"imuscope_markers": 1, "markers": [{"number": "two"}]}'
    )


def test_a_markers_file_that_cannot_be_written_leaves_the_markers_as_they_were(
    make_window, qtbot, tmp_path
):
    from imuscope.core.logs.markers import sidecar_path

    path = _marked_log(tmp_path / "walk.csv")
    window = make_window(start_live=False)
    _open(window, qtbot, path)
    sidecar_path(path).mkdir()  # a folder where the file would go: the write fails
    assert window.markers.add_replay_marker("x") is None
    assert window.banner.kind == "error" and "Cannot save the markers" in window.banner.label.text()
    assert _labels(window) == ["1", "2", "3"]


def test_a_range_cut_out_as_a_log_takes_its_markers_and_their_notes(make_window, qtbot, tmp_path):
    from imuscope.core.logs.markers import Marker, log_markers, recorded_markers, save_markers
    from imuscope.core.logs import open_log

    path = _marked_log(tmp_path / "walk.csv")  # markers 1–3 at samples 30, 200, 400
    block = open_log(path).read_all()
    recorded = recorded_markers(block)
    save_markers(
        path,
        [
            Marker(1, recorded[0].time_s, "before the range", True),
            Marker(2, recorded[1].time_s, "inside", True),
            recorded[2],
            Marker(4, 1.0, "added inside"),
        ],
        recorded,
    )
    window = make_window(start_live=False)
    _open(window, qtbot, path)
    window.range.select_range(0.5, 1.4)
    out = tmp_path / "cut.csv"
    with qtbot.waitSignal(window.range.range_exported, timeout=30000):
        window.range.export_range_log(str(out))
    markers, problem = log_markers(open_log(out).read_all(), out)
    assert problem is None
    assert [(m.number, m.note, m.recorded) for m in markers] == [
        (2, "inside", True),
        (4, "added inside", False),
    ]


def test_b_selects_the_stretch_between_the_markers_around_the_cursor(make_window, qtbot, tmp_path):
    path = _marked_log(tmp_path / "walk.csv")  # markers 1–3 at samples 30, 200, 400
    window = make_window(start_live=False)
    _open(window, qtbot, path)
    first, second, third = window.markers._marker_times
    window.replay.seek(0.5 * (second + third))
    window.markers.between_markers_action.trigger()  # B
    assert window.plots.selected_range == pytest.approx((second, third))
    assert "Selected from marker 2 to marker 3" in window.statusBar().currentMessage()
    assert window.range.range_panel.summary.text().startswith(
        f"{second:.3f} s → {third:.3f} s"
    )  # its statistics shown
    window.replay.seek(second)  # on a marker: the stretch that starts there
    window.markers.between_markers_action.trigger()
    assert window.plots.selected_range == pytest.approx((second, third))
    window.replay.seek(third + 0.1)
    window.markers.between_markers_action.trigger()
    assert window.plots.selected_range == pytest.approx((second, third))  # unchanged
    assert "not between two markers" in window.statusBar().currentMessage()


def test_a_note_the_disk_refuses_while_recording_is_said_and_the_recording_goes_on(
    make_window, qtbot, tmp_path
):
    from imuscope.core.logs.markers import sidecar_path

    window = make_window(device_url="sim://?scenario=rest&realtime=1&seed=4")
    path = window.recording.record_to(tmp_path / "refused.csv")
    sidecar_path(path).mkdir()  # a folder where the notes file would go
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > 50, timeout=20000)
    number = window.markers.add_marker()
    assert window.markers.set_live_marker_note(
        number, "cannot be kept"
    )  # written as the marker's sample is
    qtbot.waitUntil(lambda: window.banner.kind == "error", timeout=5000)
    assert (
        "cannot write the markers' notes" in window.banner.label.text()
        and str(path) in window.banner.label.text()
    )
    written = window.live.recorder.samples_written
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > written + 50, timeout=10000)
    assert window.live.recorder.error is None


def test_undo_takes_back_each_marker_change_in_turn(make_window, qtbot, tmp_path):
    from pyqtgraph.Qt import QtCore

    from imuscope.core.logs.markers import log_markers, sidecar_path
    from imuscope.core.logs import open_log

    path = _marked_log(tmp_path / "walk.csv")
    window = make_window(start_live=False)
    _open(window, qtbot, path)
    dialog = window.markers.show_markers()
    assert not dialog.undo_button.isEnabled()  # nothing changed yet
    dialog.table.item(0, 2).setText("start")  # marker 1's note
    dialog.table.selectRow(0)
    dialog.table.setFocus()
    qtbot.keyClick(dialog.table, QtCore.Qt.Key.Key_Delete)  # then it is removed, by accident
    assert _labels(window) == ["2", "3"]
    qtbot.keyClick(dialog.table, QtCore.Qt.Key.Key_Z, QtCore.Qt.KeyboardModifier.ControlModifier)
    assert _labels(window) == ["1 start", "2", "3"]  # back, with its note
    assert [(m.number, m.note) for m in log_markers(open_log(path).read_all(), path)[0]][0] == (
        1,
        "start",
    )
    dialog.undo_button.click()  # and the note taken back too: nothing left to keep, no file
    assert _labels(window) == ["1", "2", "3"] and not sidecar_path(path).exists()
    assert not dialog.undo_button.isEnabled()
    window.replay.seek(1.2)
    dialog.add_button.click()  # Add at the cursor
    assert _labels(window) == ["1", "2", "4", "3"] and dialog.undo_button.isEnabled()
