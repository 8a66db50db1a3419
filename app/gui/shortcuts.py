"""Help → Keyboard shortcuts: every shortcut of a window, read from its actions so the list
cannot fall behind them."""

from __future__ import annotations

from pyqtgraph.Qt import QtGui, QtWidgets


def shortcut_rows(window: QtWidgets.QWidget) -> list[tuple[str, str]]:
    """(key, what it does) for every action of ``window`` that has a shortcut."""
    rows = []
    for action in window.actions():
        key = action.shortcut().toString(QtGui.QKeySequence.SequenceFormat.NativeText)
        if key:
            rows.append((key, action.text().replace("&", "").rstrip("…")))
    return rows


def show_shortcuts(window: QtWidgets.QWidget) -> QtWidgets.QDialog:
    """A non-modal dialog listing :func:`shortcut_rows`; returned, shown."""
    dialog = QtWidgets.QDialog(window)
    dialog.setWindowTitle("Keyboard shortcuts")
    table = QtWidgets.QTableWidget(0, 2, dialog)
    table.setHorizontalHeaderLabels(["key", "does"])
    table.verticalHeader().setVisible(False)
    table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
    for key, text in shortcut_rows(window):
        row = table.rowCount()
        table.insertRow(row)
        table.setItem(row, 0, QtWidgets.QTableWidgetItem(key))
        table.setItem(row, 1, QtWidgets.QTableWidgetItem(text))
    table.resizeColumnsToContents()
    table.horizontalHeader().setStretchLastSection(True)
    buttons = QtWidgets.QDialogButtonBox(
        QtWidgets.QDialogButtonBox.StandardButton.Close, parent=dialog
    )
    buttons.rejected.connect(dialog.close)
    layout = QtWidgets.QVBoxLayout(dialog)
    layout.addWidget(table)
    layout.addWidget(buttons)
    dialog.resize(420, 520)
    dialog.show()
    return dialog
