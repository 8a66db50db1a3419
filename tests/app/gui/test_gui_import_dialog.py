"""The import dialog: a CSV no reader knows, dropped on the window, mapped as a user maps it.

The file is a logger's own CSV (``odd_csv``: ';', two comment lines, a units row, ms time, the x
and y axes swapped with one sign turned, g, °/s, nT, a reference in mm), written from a known
motion, so what the window loads is checked against the truth, not against the mapping.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from pyqtgraph.Qt import QtCore, QtWidgets

from tests.support.formats import G, Motion
from tests.support.formats import odd_csv

pytestmark = pytest.mark.gui


def pick(box: QtWidgets.QComboBox, text: str) -> None:
    """Choose the entry shown as ``text`` ("6: AY", "−", "ms"), as a user does from the list."""
    index = box.findText(text)
    assert index >= 0, (
        f"{box.objectName()} offers no {text!r}: {[box.itemText(i) for i in range(box.count())]}"
    )
    box.setCurrentIndex(index)


def map_as_the_logger_wrote_it(dialog) -> None:
    """x is the file's Y column, y its X column with the sign turned (what odd_csv wrote)."""
    for sensor, prefix in (("gyro", "G"), ("acc", "A"), ("mag", "M")):
        x, y, z = dialog.columns.axes[sensor]
        pick(x, f"{dialog._names.index(prefix + 'Y') + 1}: {prefix}Y")
        pick(y, f"{dialog._names.index(prefix + 'X') + 1}: {prefix}X")
        pick(dialog.columns.signs[sensor][1], "−")


def drive(window, qtbot, act, then: str = "ok"):
    """Run ``act(dialog)`` on the import dialog the window opens, then press OK (or Cancel); a
    dialog OK leaves open (a bad mapping) is cancelled after. The dialog seen is in the list returned."""
    seen = []

    def opened(dialog):
        window.drops.dialog_opened.disconnect(opened)  # one dialog each
        seen.append(dialog)

        def run():
            act(dialog)
            button = dialog.buttons.button(
                QtWidgets.QDialogButtonBox.StandardButton.Ok
                if then == "ok"
                else QtWidgets.QDialogButtonBox.StandardButton.Cancel
            )
            qtbot.mouseClick(button, QtCore.Qt.MouseButton.LeftButton)
            if dialog.isVisible():
                dialog.seen_error = dialog.error_label.text()
                dialog.reject()

        QtCore.QTimer.singleShot(0, run)

    window.drops.dialog_opened.connect(opened)
    return seen


def test_a_dropped_unknown_csv_is_mapped_in_the_dialog_loaded_right_and_remembered(
    make_window, qtbot, tmp_path
):
    motion = Motion()
    path = odd_csv(tmp_path / "mine.csv", motion)
    window = make_window(start_live=False)
    guessed = {}

    def check_guesses_then_map(dialog):
        # what was detected: the layout, the units from the units row, the time unit
        guessed.update(
            layout=dialog.layout_now(),
            gyro_unit=dialog.columns.units["gyro"].currentData(),
            acc_unit=dialog.columns.units["acc"].currentData(),
            mag_unit=dialog.columns.units["mag"].currentData(),
            time_unit=dialog.columns.time_unit.currentData(),
            pos_unit=dialog.columns.pos_unit.currentData(),
            rows=dialog.preview.rowCount(),
            first_row=dialog.preview.item(2, 0).text(),
        )
        map_as_the_logger_wrote_it(dialog)

    seen = drive(window, qtbot, check_guesses_then_map)
    window.open_paths([str(path)])
    qtbot.waitUntil(lambda: window.loaded is not None, timeout=60000)
    assert len(seen) == 1

    def unexpected(
        dialog,
    ):  # any dialog from now on is seen, and closed (a test that fails, not one that hangs)
        seen.append(dialog)
        QtCore.QTimer.singleShot(0, dialog.reject)

    window.drops.dialog_opened.connect(unexpected)
    layout = guessed.pop("layout")
    assert (layout.delimiter, layout.header_rows, layout.comment) == (";", 2, "%")
    assert guessed == {
        "gyro_unit": "deg/s",
        "acc_unit": "g",
        "mag_unit": "nT",
        "time_unit": "ms",
        "pos_unit": "mm",
        "rows": 62,
        "first_row": "0",
    }
    block = window.loaded.block
    t = block.time_s
    np.testing.assert_allclose(block.gyro_dps, np.degrees(motion.gyro_radps(t)), atol=1e-5)
    np.testing.assert_allclose(block.acc_g, motion.acc_mps2(t) / G, atol=1e-6)
    np.testing.assert_allclose(block.mag_gauss, motion.mag_ut(t) / 100, atol=1e-6)  # nT → gauss
    np.testing.assert_allclose(block.true_pos_m[0], [1.0, 2.0, 0.0])  # mm → m
    assert t[1] - t[0] == pytest.approx(0.01)  # ms → s
    assert window.loaded.log_format == "mapped-csv" and window.loaded.read_warnings == []
    assert "mapping made in the import dialog" in window.banner.text()
    from imuscope.app.column_maps import load_saved_maps

    [saved] = load_saved_maps()
    assert saved.header.startswith("stamp;GX;GY") and saved.record == window.loaded.column_map
    assert saved.record["gyro"] == {
        "columns": ["GY", "GX", "GZ"],
        "unit": "deg/s",
        "signs": [1, -1, 1],
    }

    # a second file with the same header: loaded at once with the saved mapping, and the banner says so
    other = odd_csv(tmp_path / "again.csv", Motion(duration_s=8.0))
    window.open_paths([str(other)])
    qtbot.waitUntil(
        lambda: window.loaded is not None and window.loaded.path.name == "again.csv", timeout=60000
    )
    assert len(seen) == 1  # no dialog
    assert (
        "the mapping saved for its header" in window.banner.text()
        and "column-maps.json" in window.banner.text()
    )
    assert window.banner.action_button.text() == "Change the mapping…"
    np.testing.assert_allclose(
        window.loaded.block.gyro_dps,
        np.degrees(motion.gyro_radps(window.loaded.block.time_s)),
        atol=1e-5,
    )

    # Change the mapping…: the dialog opens on the mapping in use; the gyroscope in rad/s instead (a
    # mistake: the file's are °/s) is used and remembered, and the unit check says what it sees
    window.drops.dialog_opened.disconnect(unexpected)
    changed = drive(window, qtbot, lambda dialog: pick(dialog.columns.units["gyro"], "rad/s"))
    qtbot.mouseClick(window.banner.action_button, QtCore.Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(changed) == 1, timeout=10000)
    assert (
        changed[0].columns.axes["gyro"][0].currentText() == "3: GY"
    )  # started from the saved mapping, not the guess
    qtbot.waitUntil(
        lambda: window.loaded is not None and window.loaded.column_map["gyro"]["unit"] == "rad/s",
        timeout=60000,
    )
    assert load_saved_maps()[0].record["gyro"]["unit"] == "rad/s"
    assert any("deg/s read as rad/s" in w for w in window.loaded.read_warnings)
    text = window.banner.text()
    assert window.banner.kind == "warning" and "deg/s read as rad/s" in text and "mapping" in text
    assert window.banner.action_button.text() == "Change the mapping…"


def test_a_bad_mapping_shows_the_files_line_and_problem_in_the_dialog_and_cancel_changes_nothing(
    make_window, qtbot, tmp_path
):
    path = odd_csv(tmp_path / "mine.csv", Motion())
    window = make_window(start_live=False)
    mode_before, banner_before = window.mode, window.banner.text()

    def one_header_row(dialog):
        dialog.header_rows_box.setValue(1)  # the units row ("ms;dps;…") is read as data

    seen = drive(window, qtbot, one_header_row)
    window.open_paths([str(path)])
    qtbot.waitUntil(lambda: hasattr(seen[0], "seen_error") if seen else False, timeout=10000)
    error = seen[0].seen_error
    assert f"{path}:4" in error and "'ms' is not a number" in error and "stamp" in error
    assert "Traceback" not in error and "count it in Header rows" in error
    qtbot.wait(200)
    assert (
        window.loaded is None
        and window.mode == mode_before
        and window.banner.text() == banner_before
    )
    assert window.replay.log_choice.count() == 0

    # the gyroscope left out: the dialog says what is missing, nothing is read
    def no_gyro(dialog):
        for box in dialog.columns.axes["gyro"]:
            pick(box, "—")

    seen = drive(window, qtbot, no_gyro)
    window.open_paths([str(path)])
    qtbot.waitUntil(lambda: hasattr(seen[0], "seen_error") if seen else False, timeout=10000)
    assert "gyroscope's three columns" in seen[0].seen_error
    assert window.loaded is None

    # Cancel: nothing remembered, nothing loaded
    seen = drive(window, qtbot, map_as_the_logger_wrote_it, then="cancel")
    window.open_paths([str(path)])
    qtbot.waitUntil(lambda: bool(seen) and not seen[0].isVisible(), timeout=10000)
    qtbot.wait(200)
    from imuscope.app.column_maps import load_saved_maps

    assert (
        load_saved_maps() == [] and window.loaded is None and window.replay.log_choice.count() == 0
    )


def test_save_mapping_writes_the_map_the_command_line_takes(qtbot, tmp_path, monkeypatch):
    from imuscope.app.gui.import_dialog import ImportDialog
    from imuscope.core.logs import open_log

    motion = Motion()
    path = odd_csv(tmp_path / "mine.csv", motion)
    dialog = ImportDialog(path)
    qtbot.addWidget(dialog)
    map_as_the_logger_wrote_it(dialog)
    target = tmp_path / "mine-map.json"
    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", lambda *a, **k: (str(target), ""))
    qtbot.mouseClick(dialog.save_button, QtCore.Qt.MouseButton.LeftButton)
    assert f"Saved {target}" in dialog.error_label.text()
    record = json.loads(target.read_text())
    assert record == dialog.build_mapping() and record["format"] == "imuscope-column-map"
    block = open_log(
        path, column_map=target
    ).read_all()  # as `imuscope process mine.csv --map mine-map.json` reads it
    np.testing.assert_allclose(block.acc_g, motion.acc_mps2(block.time_s) / G, atol=1e-6)
    # never over the CSV itself
    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", lambda *a, **k: (str(path), ""))
    before = path.read_bytes()
    qtbot.mouseClick(dialog.save_button, QtCore.Qt.MouseButton.LeftButton)
    assert "Cannot save the mapping" in dialog.error_label.text() and path.read_bytes() == before


def test_a_file_without_header_is_mapped_by_column_numbers_and_a_fixed_rate(qtbot, tmp_path):
    from imuscope.app.gui.import_dialog import ImportDialog
    from imuscope.core.logs import open_log
    from imuscope.core.logs.column_map import parse_column_map

    motion = Motion()
    t = np.arange(0, 10, 0.02)
    rows = np.column_stack([motion.acc_mps2(t), motion.gyro_radps(t)])
    path = tmp_path / "bare.txt"
    path.write_text("\n".join(" ".join(f"{v:.9g}" for v in row) for row in rows) + "\n")
    dialog = ImportDialog(path)
    qtbot.addWidget(dialog)
    layout = dialog.layout_now()
    assert (layout.delimiter, layout.header_rows) == (" ", 0)
    pick(dialog.columns.time_column, "none: a fixed rate")
    dialog.columns.rate_box.setValue(50.0)
    for i, box in enumerate(dialog.columns.axes["acc"]):
        pick(box, str(i + 1))
    for i, box in enumerate(dialog.columns.axes["gyro"]):
        pick(box, str(i + 4))
    pick(dialog.columns.units["acc"], "m/s²")
    pick(dialog.columns.units["gyro"], "rad/s")
    record = dialog.checked_mapping()
    assert record["time"] == {"rate_hz": 50.0} and record["gyro"]["columns"] == [4, 5, 6]
    block = open_log(path, column_map=parse_column_map(record)).read_all()
    np.testing.assert_allclose(block.gyro_dps, np.degrees(motion.gyro_radps(t)), atol=1e-5)
    np.testing.assert_allclose(block.time_s, t - t[0], atol=1e-9)


def test_a_folder_of_csvs_with_a_remembered_header_opens_them_with_it(make_window, qtbot, tmp_path):
    from imuscope.app.column_maps import remember_map

    motion = Motion()
    folder = tmp_path / "trials"
    folder.mkdir()
    for name in ("a.csv", "b.csv"):
        odd_csv(folder / name, motion)
    (folder / "notes.txt").write_text("x,y\n1,2\n")
    window = make_window(start_live=False)
    window.open_paths(
        [str(folder)]
    )  # nothing remembered yet: no log, and the banner says how to map one
    assert "drop that file: the import dialog maps its columns" in window.banner.text()
    assert window.loaded is None

    from imuscope.app.gui.import_dialog import ImportDialog

    dialog = ImportDialog(folder / "a.csv")
    qtbot.addWidget(dialog)
    map_as_the_logger_wrote_it(dialog)
    record = dialog.checked_mapping()
    remember_map(dialog.header_line(record), record)
    seen = []
    window.drops.dialog_opened.connect(
        lambda d: (seen.append(d), QtCore.QTimer.singleShot(0, d.reject))
    )
    window.open_paths([str(folder)])
    qtbot.waitUntil(lambda: window.loaded is not None, timeout=60000)
    assert seen == [] and window.replay.log_choice.count() == 2
    assert window.loaded.column_map == record
    np.testing.assert_allclose(
        window.loaded.block.acc_g, motion.acc_mps2(window.loaded.block.time_s) / G, atol=1e-6
    )


def test_file_open_of_two_unknown_csvs_with_one_header_asks_once(
    make_window, qtbot, tmp_path, monkeypatch
):
    motion = Motion()
    first, second = odd_csv(tmp_path / "one.csv", motion), odd_csv(tmp_path / "two.csv", motion)
    window = make_window(start_live=False)
    monkeypatch.setattr(
        QtWidgets.QFileDialog, "getOpenFileNames", lambda *a, **k: ([str(first), str(second)], "")
    )
    seen = drive(window, qtbot, map_as_the_logger_wrote_it)
    window.open_action.trigger()  # File → Open…
    qtbot.waitUntil(lambda: window.loaded is not None, timeout=60000)
    qtbot.wait(300)
    assert len(seen) == 1 and window.replay.log_choice.count() == 2
    assert {str(first), str(second)} <= set(window.session.column_maps)
    window.replay.open_files(
        [str(second)]
    )  # chosen in the Replay bar's list: read with its mapping
    qtbot.waitUntil(lambda: window.loaded.path.name == "two.csv", timeout=60000)
    np.testing.assert_allclose(
        window.loaded.block.gyro_dps,
        np.degrees(motion.gyro_radps(window.loaded.block.time_s)),
        atol=1e-5,
    )
