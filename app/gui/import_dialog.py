"""The import dialog for a CSV no reader recognises (PlotJuggler's CSV loader is the model).

It shows the file's first rows as a table and the layout it detected (delimiter, comment
prefix, header rows: all editable), and asks which column is the time (and its unit, or a
fixed rate), which column is each axis of the gyroscope, the accelerometer and the compass (the
order chosen is the sensor's x, y, z; a sign per axis) with their units, and, optionally, a
reference (quaternion w, x, y, z; position and its unit): those widgets are
``imuscope.app.gui.import_columns``. OK makes exactly the column map
``imuscope.core.logs.column_map`` validates (the JSON ``imuscope process FILE --map MAP.json`` takes),
reads the file with it as a trial, and closes only when that works; a problem (the map's or
the file's: which line, which column) is shown in the dialog. "Save mapping…" writes it as
MAP.json. The first guesses come from ``imuscope.core.logs.column_guess``.
"""

from __future__ import annotations

from pathlib import Path

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.app.gui.import_columns import NOT_IN_FILE, ColumnsBox
from imuscope.core.errors import ImuscopeError, LogFormatError
from imuscope.core.logs.column_guess import Layout, guess_layout, guess_mapping, split_lines

PREVIEW_ROWS = 60  # rows shown in the table
TRIAL_BYTES = 32 << 20  # the trial read on OK reads the whole file up to this, else its first part
DELIMITER_CHOICES = (("comma  ,", ","), ("semicolon  ;", ";"), ("tab", "\t"), ("space", " "))


class ImportDialog(QtWidgets.QDialog):
    """Map the columns of the CSV at ``path``; ``mapping`` is the column map once accepted.
    ``initial``: a column map to start from (changing a remembered one) instead of the guesses."""

    def __init__(self, path, parent=None, initial: dict | None = None):
        super().__init__(parent)
        from imuscope.app.column_maps import file_head_text

        self.path = Path(path)
        self.mapping: dict | None = None
        self.setWindowTitle(f"Import {self.path.name}")
        self.setObjectName("import-dialog")
        self._text = file_head_text(self.path, 1 << 20)  # the preview and the first guesses
        self._names: list[str] = []
        layout = QtWidgets.QVBoxLayout(self)
        intro = QtWidgets.QLabel(
            f"<b>{self.path.name}</b> is in no format imuscope knows. Say which column is "
            "what; the mapping is remembered for files with the same header."
        )
        intro.setWordWrap(True)
        layout.addWidget(intro)
        layout.addLayout(self._build_layout_row())
        self.preview = QtWidgets.QTableWidget(objectName="preview")
        self.preview.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.preview.setMinimumHeight(180)
        layout.addWidget(self.preview, 1)
        self.columns = ColumnsBox()
        layout.addWidget(self.columns)
        self.error_label = QtWidgets.QLabel(objectName="import-error")
        self.error_label.setWordWrap(True)
        self.error_label.setTextInteractionFlags(
            QtCore.Qt.TextInteractionFlag.TextSelectableByMouse
        )
        self.error_label.hide()
        layout.addWidget(self.error_label)
        self.buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        self.save_button = self.buttons.addButton(
            "Save mapping…", QtWidgets.QDialogButtonBox.ButtonRole.ActionRole
        )
        self.save_button.setToolTip(
            "Write the mapping as MAP.json, for imuscope process FILE --map MAP.json"
        )
        self.save_button.clicked.connect(self.save_mapping)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        layout.addWidget(self.buttons)
        self.resize(1080, 760)
        detected = (
            guess_layout(self._text)
            if initial is None
            else Layout(
                initial.get("delimiter") or guess_layout(self._text).delimiter,
                initial.get("header_rows", 1),
                initial.get("comment"),
            )
        )
        self._set_layout(detected)
        self._refresh(guess=initial is None)
        if initial is not None:
            self.set_mapping(initial)

    # --- building ---------------------------------------------------------------------------
    def _build_layout_row(self) -> QtWidgets.QHBoxLayout:
        row = QtWidgets.QHBoxLayout()
        self.delimiter_box = QtWidgets.QComboBox(objectName="delimiter")
        for title, value in DELIMITER_CHOICES:
            self.delimiter_box.addItem(title, value)
        self.header_rows_box = QtWidgets.QSpinBox(objectName="header-rows", minimum=0, maximum=20)
        self.header_rows_box.setToolTip(
            "Lines of header: the first names the columns, the others (units, notes) "
            "are skipped; 0: no header, columns are numbered from 1"
        )
        self.comment_edit = QtWidgets.QLineEdit(objectName="comment", placeholderText="none")
        self.comment_edit.setMaximumWidth(60)
        self.comment_edit.setToolTip("Lines starting with this before the header are skipped")
        for label, widget in (
            ("Delimiter", self.delimiter_box),
            ("Header rows", self.header_rows_box),
            ("Comment lines start with", self.comment_edit),
        ):
            row.addWidget(QtWidgets.QLabel(label))
            row.addWidget(widget)
            row.addSpacing(12)
        row.addStretch(1)
        self.delimiter_box.currentIndexChanged.connect(lambda _: self._refresh())
        self.header_rows_box.valueChanged.connect(lambda _: self._refresh())
        self.comment_edit.editingFinished.connect(self._refresh)
        return row

    # --- layout and preview -----------------------------------------------------------------
    def layout_now(self) -> Layout:
        return Layout(
            self.delimiter_box.currentData(),
            self.header_rows_box.value(),
            self.comment_edit.text().strip() or None,
        )

    def _set_layout(self, layout: Layout) -> None:
        for widget in (self.delimiter_box, self.header_rows_box, self.comment_edit):
            widget.blockSignals(True)
        self.delimiter_box.setCurrentIndex(max(0, self.delimiter_box.findData(layout.delimiter)))
        self.header_rows_box.setValue(layout.header_rows)
        self.comment_edit.setText(layout.comment or "")
        for widget in (self.delimiter_box, self.header_rows_box, self.comment_edit):
            widget.blockSignals(False)

    def _refresh(self, guess: bool = True) -> None:
        """The preview and the column lists for the layout shown; fresh guesses when the columns changed."""
        lines = split_lines(self._text, self.layout_now(), PREVIEW_ROWS)
        self._fill_preview(lines)
        changed = lines.names != self._names
        self._names = lines.names
        if changed:
            self.columns.set_names(self._names)
            if guess:
                self.columns.apply_guess(guess_mapping(lines))
        self.error_label.hide()

    def _fill_preview(self, lines) -> None:
        rows = lines.header + lines.data
        table = self.preview
        width = max([len(lines.names)] + [len(cells) for _, cells in rows])
        table.clear()
        table.setColumnCount(width)
        table.setRowCount(len(rows))
        table.setHorizontalHeaderLabels(
            [
                f"{j + 1}: {lines.names[j]}"
                if j < len(lines.names) and lines.names[j] != str(j + 1)
                else str(j + 1)
                for j in range(width)
            ]
        )
        table.setVerticalHeaderLabels([str(number) for number, _ in rows])
        header_brush = QtGui.QBrush(QtGui.QColor("#e4e9f0"))
        for r, (_, cells) in enumerate(rows):
            for c, cell in enumerate(cells):
                item = QtWidgets.QTableWidgetItem(cell.strip())
                if r < len(lines.header):
                    item.setBackground(header_brush)
                    item.setToolTip(
                        "a header row (names the columns)" if r == 0 else "a header row, skipped"
                    )
                table.setItem(r, c, item)
        table.resizeColumnsToContents()

    # --- the mapping ------------------------------------------------------------------------
    def _reference(self, index: int):
        """How the map names column ``index`` (from 0): its header name when it has one that no
        other column shares, else its number from 1."""
        layout = self.layout_now()
        name = self._names[index] if index < len(self._names) else ""
        if layout.header_rows and name and self._names.count(name) == 1 and name != str(index + 1):
            return name
        return index + 1

    def build_mapping(self) -> dict:
        """The column map the widgets describe (not yet validated). Raises LogFormatError."""
        from imuscope.core.logs.column_map import FORMAT_NAME

        layout = self.layout_now()
        record = {
            "format": FORMAT_NAME,
            "version": 1,
            "delimiter": layout.delimiter,
            "header_rows": layout.header_rows,
        }
        if layout.comment:
            record["comment"] = layout.comment
        record.update(self.columns.map_fields(self._reference, self.path))
        return record

    def set_mapping(self, record: dict) -> None:
        """Show the column map ``record`` (a remembered one being changed)."""
        self._set_layout(
            Layout(
                record.get("delimiter") or self.delimiter_box.currentData(),
                record.get("header_rows", 1),
                record.get("comment"),
            )
        )
        self._refresh(guess=False)

        def index(reference) -> int:
            if isinstance(reference, int):
                return reference - 1
            return self._names.index(reference) if reference in self._names else NOT_IN_FILE

        self.columns.show_fields(record, index)

    def checked_mapping(self) -> dict:
        """The mapping, validated by ``imuscope.core.logs.column_map`` and tried on the file (all of it up
        to TRIAL_BYTES). Raises LogFormatError naming the file, line and problem."""
        from imuscope.core.logs.column_map import parse_column_map, read_mapped

        record = self.build_mapping()
        cmap = parse_column_map(record, f"the mapping for {self.path.name}")
        text = None
        if self.path.stat().st_size > TRIAL_BYTES:
            from imuscope.app.column_maps import file_head_text

            text = file_head_text(self.path, TRIAL_BYTES)
            text = text[: text.rfind("\n") + 1]  # no cut line
        reader = read_mapped(self.path, cmap, text)
        if len(reader.read_all()) < 2:
            raise LogFormatError(
                self.path, "the mapping reads fewer than two samples from the file"
            )
        return record

    def header_line(self, record: dict) -> str | None:
        """The file's header line as the mapping ``record`` reads it: what it is remembered by."""
        from imuscope.app.column_maps import header_of

        return header_of(self._text, record)

    def show_error(self, message: str, good: bool = False) -> None:
        """A problem (red) or, ``good``, a confirmation (green) under the columns."""
        self.error_label.setStyleSheet("color:#2e6b30;" if good else "color:#b42318;")
        self.error_label.setText(message)
        self.error_label.show()

    def accept(self) -> None:
        try:
            self.mapping = self.checked_mapping()
        except LogFormatError as exc:
            self.mapping = None
            self.show_error(self._explained(exc))
            return
        super().accept()

    def _explained(self, error: LogFormatError) -> str:
        """The error, with what to change when the cause is plain: text in the first data rows is
        a header row not counted."""
        text = str(error)
        lines = split_lines(self._text, self.layout_now(), 3)
        first_data = [number for number, _ in lines.data]
        if "is not a number" in error.problem and error.line in first_data:
            text += " — if that line is part of the header (units, notes), count it in Header rows"
        return text

    def save_mapping(self) -> None:
        """Save mapping…: the mapping as MAP.json (checked first; never over the CSV itself)."""
        from imuscope.app.gui.exports import ask_save_path

        try:
            record = self.checked_mapping()
        except LogFormatError as exc:
            self.show_error(self._explained(exc))
            return
        target = ask_save_path(
            self, "Save the column mapping", self.path.stem + "-map.json", "Column maps (*.json)"
        )
        if target:
            self.save_mapping_to(target, record)

    def save_mapping_to(self, target, record: dict) -> bool:
        from imuscope.app.column_maps import map_text
        from imuscope.core.files.outputs import replace_when_complete

        try:
            replace_when_complete(
                Path(target),
                lambda partial: partial.write_text(map_text(record), encoding="utf-8"),
                inputs=(self.path,),
            )
        except (OSError, ImuscopeError) as exc:  # OutputIsInput: the CSV itself was chosen
            self.show_error(f"Cannot save the mapping: {exc}")
            return False
        self.show_error(
            f"Saved {target}: imuscope process {self.path.name} --map {Path(target).name}",
            good=True,
        )
        return True
