"""The Markers dialog (Replay → Markers…): every marker of the recording or of the loaded log in a
table, to go to one, edit its note, add, remove or undo. It only shows markers and asks for
changes by signal; ``imuscope.app.gui.marker_notes`` (``MarkersPart``) makes and saves them.
"""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.core.logs.markers import Marker

_COLUMNS = ("#", "time (s)", "note", "from")


class MarkersDialog(QtWidgets.QDialog):
    """The markers of the recording in progress or of the loaded log, in time order. A note is
    edited in its cell; a double-click (or Go to) seeks a replay there."""

    go_to = QtCore.Signal(float)
    note_edited = QtCore.Signal(int, str)
    add_requested = QtCore.Signal()
    remove_requested = QtCore.Signal(int)
    undo_requested = QtCore.Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setWindowTitle("Markers")
        self.resize(560, 360)
        self._filling = False
        self.summary = QtWidgets.QLabel(wordWrap=True)
        self.table = QtWidgets.QTableWidget(0, len(_COLUMNS))
        self.table.setHorizontalHeaderLabels(_COLUMNS)
        self.table.verticalHeader().hide()
        self.table.horizontalHeader().setSectionResizeMode(
            2, QtWidgets.QHeaderView.ResizeMode.Stretch
        )
        self.table.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        self.table.itemChanged.connect(self._on_item_changed)
        self.table.cellDoubleClicked.connect(
            lambda row, column: column != 2 and self._go_to_row(row)
        )
        self.go_button = QtWidgets.QPushButton(
            "Go to", clicked=lambda: self._go_to_row(self.table.currentRow())
        )
        self.add_button = QtWidgets.QPushButton(
            "Add at the cursor", clicked=lambda: self.add_requested.emit()
        )
        self.remove_button = QtWidgets.QPushButton("Remove", clicked=self._remove_current)
        self.undo_button = QtWidgets.QPushButton(
            "Undo",
            clicked=lambda: self.undo_requested.emit(),
            toolTip="The markers as they were before the last change (Ctrl+Z)",
        )
        self.table.installEventFilter(self)  # Delete removes the selected marker (see eventFilter)
        buttons = QtWidgets.QHBoxLayout()
        for button in (self.go_button, self.add_button, self.remove_button, self.undo_button):
            buttons.addWidget(button)
        buttons.addStretch(1)
        buttons.addWidget(QtWidgets.QPushButton("Close", clicked=self.close))
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(self.table, 1)
        layout.addLayout(buttons)
        self.markers: list[Marker] = []

    def show_markers(
        self,
        markers: list[Marker],
        summary: str,
        replay: bool,
        editable: bool,
        can_undo: bool = False,
    ) -> None:
        """Fill the table. ``replay``: markers can be gone to, added and removed; ``editable``:
        notes can be changed (not when the markers file is damaged, nor without a recording);
        ``can_undo``: a change of them can be taken back."""
        current = self.current_number()
        self._filling = True
        self.markers = list(markers)
        self.table.setRowCount(len(markers))
        for row, marker in enumerate(markers):
            cells = (
                str(marker.number),
                f"{marker.time_s:.3f}",
                marker.note,
                "log" if marker.recorded else "added",
            )
            for column, text in enumerate(cells):
                item = QtWidgets.QTableWidgetItem(text)
                flags = QtCore.Qt.ItemFlag.ItemIsEnabled | QtCore.Qt.ItemFlag.ItemIsSelectable
                if column == 2 and editable:
                    flags |= QtCore.Qt.ItemFlag.ItemIsEditable
                item.setFlags(flags)
                if column == 3:
                    item.setToolTip(
                        "set while recording (the log's marker column)"
                        if marker.recorded
                        else "added on replay (kept in the markers file)"
                    )
                self.table.setItem(row, column, item)
            if marker.number == current:
                self.table.selectRow(row)
        self.table.resizeColumnToContents(0)
        self.table.resizeColumnToContents(1)
        self._filling = False
        self.summary.setText(summary)
        self.go_button.setEnabled(replay and bool(markers))
        self.add_button.setEnabled(replay and editable)
        self.remove_button.setEnabled(replay and editable and bool(markers))
        self.undo_button.setEnabled(replay and editable and can_undo)

    def eventFilter(self, watched, event) -> bool:
        """Delete on the table removes the selected marker, as in a file list, and Ctrl+Z undoes
        the last change (a note being typed has its own editor, which takes the keys first)."""
        if watched is self.table and event.type() == QtCore.QEvent.Type.KeyPress:
            if event.key() == QtCore.Qt.Key.Key_Delete and self.remove_button.isEnabled():
                self._remove_current()
                return True
            if event.matches(QtGui.QKeySequence.StandardKey.Undo) and self.undo_button.isEnabled():
                self.undo_requested.emit()
                return True
        return super().eventFilter(watched, event)

    def current_number(self) -> int | None:
        row = self.table.currentRow()
        return self.markers[row].number if 0 <= row < len(self.markers) else None

    def _go_to_row(self, row: int) -> None:
        if 0 <= row < len(self.markers) and self.go_button.isEnabled():
            self.go_to.emit(self.markers[row].time_s)

    def _remove_current(self) -> None:
        number = self.current_number()
        if number is not None:
            self.remove_requested.emit(number)

    def _on_item_changed(self, item) -> None:
        if not self._filling and item.column() == 2 and 0 <= item.row() < len(self.markers):
            self.note_edited.emit(self.markers[item.row()].number, item.text())
