"""The import dialog for a CSV no reader recognises (PlotJuggler's CSV loader is the model).

It shows the file's first rows as a table and the layout it detected (delimiter, comment
prefix, header rows: all editable), and asks which column is the time (and its unit, or a
fixed rate), which column is each axis of the gyroscope, the accelerometer and the compass (the
order chosen is the sensor's x, y, z; a sign per axis) with their units, and, optionally, a
reference (quaternion w, x, y, z; position and its unit). OK makes exactly the column map
``core.logs.column_map`` validates (the JSON ``imuscope process FILE --map MAP.json`` takes),
reads the file with it as a trial, and closes only when that works; a problem (the map's or
the file's: which line, which column) is shown in the dialog. "Save mapping…" writes it as
MAP.json. The first guesses come from ``core.logs.column_guess``.
"""

from __future__ import annotations

from pathlib import Path

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from core.errors import ImuscopeError, LogFormatError
from core.logs.column_guess import SENSORS, TIME_UNITS, UNITS, Layout, guess_layout, guess_mapping, split_lines

PREVIEW_ROWS = 60  # rows shown in the table
TRIAL_BYTES = 32 << 20  # the trial read on OK reads the whole file up to this, else its first part
DELIMITER_CHOICES = (("comma  ,", ","), ("semicolon  ;", ";"), ("tab", "\t"), ("space", " "))
SENSOR_TITLES = {"gyro": "Gyroscope", "acc": "Accelerometer", "mag": "Compass"}
UNIT_TITLES = {"rad/s": "rad/s", "deg/s": "°/s", "m/s2": "m/s²", "g": "g", "uT": "µT", "gauss": "gauss (G)",
               "mG": "mG", "nT": "nT", "s": "s", "ms": "ms", "us": "µs", "ns": "ns", "m": "m", "mm": "mm"}
NOT_IN_FILE = -1
NO_TIME_COLUMN = -2  # the time is the row number over a fixed rate


class ImportDialog(QtWidgets.QDialog):
    """Map the columns of the CSV at ``path``; ``mapping`` is the column map once accepted.
    ``initial``: a column map to start from (changing a remembered one) instead of the guesses."""

    def __init__(self, path, parent=None, initial: dict | None = None):
        super().__init__(parent)
        from app.column_maps import file_head_text

        self.path = Path(path)
        self.mapping: dict | None = None
        self.setWindowTitle(f"Import {self.path.name}")
        self.setObjectName("import-dialog")
        self._text = file_head_text(self.path, 1 << 20)  # the preview and the first guesses
        self._names: list[str] = []
        layout = QtWidgets.QVBoxLayout(self)
        intro = QtWidgets.QLabel(f"<b>{self.path.name}</b> is in no format imuscope knows. Say which column is "
                                 "what; the mapping is remembered for files with the same header.")
        intro.setWordWrap(True)
        layout.addWidget(intro)
        layout.addLayout(self._build_layout_row())
        self.preview = QtWidgets.QTableWidget(objectName="preview")
        self.preview.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.preview.setMinimumHeight(180)
        layout.addWidget(self.preview, 1)
        layout.addWidget(self._build_columns_box())
        self.error_label = QtWidgets.QLabel(objectName="import-error")
        self.error_label.setWordWrap(True)
        self.error_label.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.error_label.hide()
        layout.addWidget(self.error_label)
        self.buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Ok
                                                  | QtWidgets.QDialogButtonBox.StandardButton.Cancel)
        self.save_button = self.buttons.addButton("Save mapping…", QtWidgets.QDialogButtonBox.ButtonRole.ActionRole)
        self.save_button.setToolTip("Write the mapping as MAP.json, for imuscope process FILE --map MAP.json")
        self.save_button.clicked.connect(self.save_mapping)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        layout.addWidget(self.buttons)
        self.resize(1080, 760)
        detected = guess_layout(self._text) if initial is None else Layout(
            initial.get("delimiter") or guess_layout(self._text).delimiter, initial.get("header_rows", 1), initial.get("comment"))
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
        self.header_rows_box.setToolTip("Lines of header: the first names the columns, the others (units, notes) "
                                        "are skipped; 0: no header, columns are numbered from 1")
        self.comment_edit = QtWidgets.QLineEdit(objectName="comment", placeholderText="none")
        self.comment_edit.setMaximumWidth(60)
        self.comment_edit.setToolTip("Lines starting with this before the header are skipped")
        for label, widget in (("Delimiter", self.delimiter_box), ("Header rows", self.header_rows_box),
                              ("Comment lines start with", self.comment_edit)):
            row.addWidget(QtWidgets.QLabel(label))
            row.addWidget(widget)
            row.addSpacing(12)
        row.addStretch(1)
        self.delimiter_box.currentIndexChanged.connect(lambda _: self._refresh())
        self.header_rows_box.valueChanged.connect(lambda _: self._refresh())
        self.comment_edit.editingFinished.connect(self._refresh)
        return row

    def _column_box(self, name: str, optional: bool = True) -> QtWidgets.QComboBox:
        box = QtWidgets.QComboBox(objectName=name)
        box.setMinimumContentsLength(10)
        box.setSizeAdjustPolicy(QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        box.setProperty("optional", optional)
        return box

    def _unit_box(self, name: str, units) -> QtWidgets.QComboBox:
        box = QtWidgets.QComboBox(objectName=name)
        for unit in units:
            box.addItem(UNIT_TITLES.get(unit, unit), unit)
        return box

    def _build_columns_box(self) -> QtWidgets.QGroupBox:
        """One row a sensor: for each axis its letter, a sign and a column; the unit last."""
        group = QtWidgets.QGroupBox("Columns")
        grid = QtWidgets.QGridLayout(group)
        unit_column = 13

        def axis_label(text: str, row: int, axis: int) -> None:
            grid.addWidget(QtWidgets.QLabel(f"<b>{text}</b>"), row, 1 + 3 * axis, QtCore.Qt.AlignmentFlag.AlignRight)

        self.time_column = self._column_box("time-column", optional=False)
        self.time_unit = self._unit_box("time-unit", TIME_UNITS)
        self.rate_box = QtWidgets.QDoubleSpinBox(objectName="rate-hz", minimum=0.01, maximum=100000.0, decimals=2,
                                                 value=100.0, suffix=" Hz")
        self.rate_box.setToolTip("The sampling rate, for a file without a time column")
        grid.addWidget(QtWidgets.QLabel("Time"), 0, 0)
        grid.addWidget(self.time_column, 0, 3)
        grid.addWidget(QtWidgets.QLabel("without a time column, a fixed rate"), 0, 4, 1, 5, QtCore.Qt.AlignmentFlag.AlignRight)
        grid.addWidget(self.rate_box, 0, 9)
        grid.addWidget(self.time_unit, 0, unit_column)
        self.time_column.currentIndexChanged.connect(self._on_time_column)
        self.axes, self.signs, self.units = {}, {}, {}
        for row, sensor in enumerate(SENSORS, start=1):
            grid.addWidget(QtWidgets.QLabel(SENSOR_TITLES[sensor] + (" (needed)" if sensor == "gyro" else "")), row, 0)
            self.axes[sensor] = [self._column_box(f"{sensor}-{a}") for a in "xyz"]
            self.signs[sensor] = []
            for i, column_box in enumerate(self.axes[sensor]):
                sign = QtWidgets.QComboBox(objectName=f"{sensor}-{'xyz'[i]}-sign")
                sign.addItem("+", 1)
                sign.addItem("−", -1)
                sign.setToolTip("− : the column counts the other way (a flipped axis)")
                sign.setFixedWidth(48)
                self.signs[sensor].append(sign)
                axis_label("xyz"[i], row, i)
                grid.addWidget(sign, row, 2 + 3 * i)
                grid.addWidget(column_box, row, 3 + 3 * i)
            self.units[sensor] = self._unit_box(f"{sensor}-unit", UNITS[sensor])
            grid.addWidget(self.units[sensor], row, unit_column)
        grid.addWidget(QtWidgets.QLabel("Reference attitude"), 4, 0)
        self.quat = [self._column_box(f"quat-{a}") for a in "wxyz"]
        for i, column_box in enumerate(self.quat):
            axis_label("wxyz"[i], 4, i)
            grid.addWidget(column_box, 4, 2 + 3 * i, 1, 2)
        self.frame_box = QtWidgets.QComboBox(objectName="reference-frame")
        self.frame_box.addItem("motion capture (aligned when scored)", "other")
        self.frame_box.addItem("already sensor→ENU", "enu")
        grid.addWidget(self.frame_box, 4, unit_column)
        grid.addWidget(QtWidgets.QLabel("Reference position"), 5, 0)
        self.pos = [self._column_box(f"pos-{a}") for a in "xyz"]
        for i, column_box in enumerate(self.pos):
            axis_label("xyz"[i], 5, i)
            grid.addWidget(column_box, 5, 2 + 3 * i, 1, 2)
        self.pos_unit = self._unit_box("pos-unit", ("m", "mm"))
        grid.addWidget(self.pos_unit, 5, unit_column)
        for column in (3, 6, 9, 12):
            grid.setColumnStretch(column, 1)
        grid.setColumnMinimumWidth(unit_column - 1, 16)
        note = QtWidgets.QLabel("The columns chosen for x, y, z are the sensor's own axes in that order (a sign "
                                "flips one); the reference quaternion turns sensor into world, w first. A reference "
                                "position needs the attitude too. Units are picked on the right.")
        note.setWordWrap(True)
        note.setStyleSheet("color:#666;")
        grid.addWidget(note, 6, 0, 1, unit_column + 1)
        return group

    # --- layout and preview -----------------------------------------------------------------
    def layout_now(self) -> Layout:
        return Layout(self.delimiter_box.currentData(), self.header_rows_box.value(),
                      self.comment_edit.text().strip() or None)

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
            self._fill_column_boxes()
            if guess:
                self._apply_guess(lines)
        self.error_label.hide()

    def _fill_preview(self, lines) -> None:
        rows = lines.header + lines.data
        table = self.preview
        width = max([len(lines.names)] + [len(cells) for _, cells in rows])
        table.clear()
        table.setColumnCount(width)
        table.setRowCount(len(rows))
        table.setHorizontalHeaderLabels([f"{j + 1}: {lines.names[j]}" if j < len(lines.names) and lines.names[j] != str(j + 1)
                                         else str(j + 1) for j in range(width)])
        table.setVerticalHeaderLabels([str(number) for number, _ in rows])
        header_brush = QtGui.QBrush(QtGui.QColor("#e4e9f0"))
        for r, (_, cells) in enumerate(rows):
            for c, cell in enumerate(cells):
                item = QtWidgets.QTableWidgetItem(cell.strip())
                if r < len(lines.header):
                    item.setBackground(header_brush)
                    item.setToolTip("a header row (names the columns)" if r == 0 else "a header row, skipped")
                table.setItem(r, c, item)
        table.resizeColumnsToContents()

    def _fill_column_boxes(self) -> None:
        boxes = [self.time_column, *(b for axes in self.axes.values() for b in axes), *self.quat, *self.pos]
        for box in boxes:
            box.blockSignals(True)
            box.clear()
            if box is self.time_column:
                box.addItem("none: a fixed rate", NO_TIME_COLUMN)
            else:
                box.addItem("—", NOT_IN_FILE)
            for j, name in enumerate(self._names):
                box.addItem(name if name == str(j + 1) else f"{j + 1}: {name}", j)
            box.blockSignals(False)
        self._on_time_column()

    def _apply_guess(self, lines) -> None:
        guess = guess_mapping(lines)
        self._choose(self.time_column, NO_TIME_COLUMN if guess.time is None else guess.time)
        self.time_unit.setCurrentIndex(max(0, self.time_unit.findData(guess.time_unit)))
        for sensor in SENSORS:
            columns, unit = guess.sensors.get(sensor, ([NOT_IN_FILE] * 3, UNITS[sensor][0]))
            for box, column in zip(self.axes[sensor], columns):
                self._choose(box, column)
            self.units[sensor].setCurrentIndex(max(0, self.units[sensor].findData(unit)))
        for boxes, columns in ((self.quat, guess.quat or [NOT_IN_FILE] * 4), (self.pos, guess.pos or [NOT_IN_FILE] * 3)):
            for box, column in zip(boxes, columns):
                self._choose(box, column)
        self.pos_unit.setCurrentIndex(max(0, self.pos_unit.findData(guess.pos_unit)))

    @staticmethod
    def _choose(box: QtWidgets.QComboBox, column: int) -> None:
        box.setCurrentIndex(max(0, box.findData(column)))

    def _on_time_column(self) -> None:
        fixed = self.time_column.currentData() == NO_TIME_COLUMN
        self.rate_box.setEnabled(fixed)
        self.time_unit.setEnabled(not fixed)

    # --- the mapping ------------------------------------------------------------------------
    def _reference(self, index: int):
        """How the map names column ``index`` (from 0): its header name when it has one that no
        other column shares, else its number from 1."""
        layout = self.layout_now()
        name = self._names[index] if index < len(self._names) else ""
        if layout.header_rows and name and self._names.count(name) == 1 and name != str(index + 1):
            return name
        return index + 1

    def _columns(self, boxes, what: str) -> list | None:
        chosen = [box.currentData() for box in boxes]
        if all(c == NOT_IN_FILE for c in chosen):
            return None
        if NOT_IN_FILE in chosen:
            raise LogFormatError(self.path, f"choose a column for every axis of the {what}, or none")
        return [self._reference(c) for c in chosen]

    def build_mapping(self) -> dict:
        """The column map the widgets describe (not yet validated). Raises LogFormatError."""
        from core.logs.column_map import FORMAT_NAME

        layout = self.layout_now()
        record = {"format": FORMAT_NAME, "version": 1, "delimiter": layout.delimiter, "header_rows": layout.header_rows}
        if layout.comment:
            record["comment"] = layout.comment
        if self.time_column.currentData() == NO_TIME_COLUMN:
            record["time"] = {"rate_hz": round(self.rate_box.value(), 6)}
        else:
            record["time"] = {"column": self._reference(self.time_column.currentData()), "unit": self.time_unit.currentData()}
        for sensor in SENSORS:
            columns = self._columns(self.axes[sensor], SENSOR_TITLES[sensor].lower())
            if columns is None:
                if sensor == "gyro":
                    raise LogFormatError(self.path, "choose the gyroscope's three columns (every log needs them)")
                continue
            record[sensor] = {"columns": columns, "unit": self.units[sensor].currentData(),
                              "signs": [box.currentData() for box in self.signs[sensor]]}
        quat = self._columns(self.quat, "reference attitude")
        pos = self._columns(self.pos, "reference position")
        if pos is not None and quat is None:
            raise LogFormatError(self.path, "a reference position needs the reference attitude's columns too")
        if quat is not None:
            record["reference"] = {"quat": quat, "frame": self.frame_box.currentData()}
            if pos is not None:
                record["reference"].update(pos=pos, pos_unit=self.pos_unit.currentData())
        return record

    def set_mapping(self, record: dict) -> None:
        """Show the column map ``record`` (a remembered one being changed)."""
        self._set_layout(Layout(record.get("delimiter") or self.delimiter_box.currentData(),
                                record.get("header_rows", 1), record.get("comment")))
        self._refresh(guess=False)

        def index(reference) -> int:
            if isinstance(reference, int):
                return reference - 1
            return self._names.index(reference) if reference in self._names else NOT_IN_FILE

        time = record.get("time", {})
        self._choose(self.time_column, NO_TIME_COLUMN if "rate_hz" in time else index(time.get("column")))
        if "rate_hz" in time:
            self.rate_box.setValue(float(time["rate_hz"]))
        self.time_unit.setCurrentIndex(max(0, self.time_unit.findData(time.get("unit", "s"))))
        for sensor in SENSORS:
            spec = record.get(sensor)
            for i, box in enumerate(self.axes[sensor]):
                self._choose(box, index(spec["columns"][i]) if spec else NOT_IN_FILE)
                self.signs[sensor][i].setCurrentIndex(self.signs[sensor][i].findData((spec or {}).get("signs", [1, 1, 1])[i]))
            if spec:
                self.units[sensor].setCurrentIndex(max(0, self.units[sensor].findData(spec["unit"])))
        ref = record.get("reference") or {}
        for boxes, key in ((self.quat, "quat"), (self.pos, "pos")):
            for i, box in enumerate(boxes):
                self._choose(box, index(ref[key][i]) if key in ref else NOT_IN_FILE)
        self.frame_box.setCurrentIndex(max(0, self.frame_box.findData(ref.get("frame", "other"))))
        self.pos_unit.setCurrentIndex(max(0, self.pos_unit.findData(ref.get("pos_unit", "m"))))

    def checked_mapping(self) -> dict:
        """The mapping, validated by ``core.logs.column_map`` and tried on the file (all of it up
        to TRIAL_BYTES). Raises LogFormatError naming the file, line and problem."""
        from core.logs.column_map import parse_column_map, read_mapped

        record = self.build_mapping()
        cmap = parse_column_map(record, f"the mapping for {self.path.name}")
        text = None
        if self.path.stat().st_size > TRIAL_BYTES:
            from app.column_maps import file_head_text

            text = file_head_text(self.path, TRIAL_BYTES)
            text = text[: text.rfind("\n") + 1]  # no cut line
        reader = read_mapped(self.path, cmap, text)
        if len(reader.read_all()) < 2:
            raise LogFormatError(self.path, "the mapping reads fewer than two samples from the file")
        return record

    def header_line(self, record: dict) -> str | None:
        """The file's header line as the mapping ``record`` reads it: what it is remembered by."""
        from app.column_maps import header_of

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
        from app.gui.exports import ask_save_path

        try:
            record = self.checked_mapping()
        except LogFormatError as exc:
            self.show_error(self._explained(exc))
            return
        target = ask_save_path(self, "Save the column mapping", self.path.stem + "-map.json", "Column maps (*.json)")
        if target:
            self.save_mapping_to(target, record)

    def save_mapping_to(self, target, record: dict) -> bool:
        from app.column_maps import map_text
        from core.complete_files import replace_when_complete

        try:
            replace_when_complete(Path(target), lambda partial: partial.write_text(map_text(record), encoding="utf-8"),
                                  inputs=(self.path,))
        except (OSError, ImuscopeError) as exc:  # OutputIsInput: the CSV itself was chosen
            self.show_error(f"Cannot save the mapping: {exc}")
            return False
        self.show_error(f"Saved {target}: imuscope process {self.path.name} --map {Path(target).name}", good=True)
        return True
