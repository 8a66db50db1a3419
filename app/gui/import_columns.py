"""The import dialog's Columns group: which column of the file is the time (and its unit, or a
fixed rate), each axis of the gyroscope, the accelerometer and the compass (a sign per axis, the
unit last) and, optionally, the reference attitude and position.

The widgets only; the dialog (``imuscope.app.gui.import_dialog``) gives them the file's column names and
the first guesses (``imuscope.core.logs.column_guess``), and turns what they say into a column map.
"""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.column_guess import SENSORS, TIME_UNITS, UNITS

SENSOR_TITLES = {"gyro": "Gyroscope", "acc": "Accelerometer", "mag": "Compass"}
UNIT_TITLES = {
    "rad/s": "rad/s",
    "deg/s": "°/s",
    "m/s2": "m/s²",
    "g": "g",
    "uT": "µT",
    "gauss": "gauss (G)",
    "mG": "mG",
    "nT": "nT",
    "s": "s",
    "ms": "ms",
    "us": "µs",
    "ns": "ns",
    "m": "m",
    "mm": "mm",
}
NOT_IN_FILE = -1
NO_TIME_COLUMN = -2  # the time is the row number over a fixed rate


def _column_box(name: str, optional: bool = True) -> QtWidgets.QComboBox:
    box = QtWidgets.QComboBox(objectName=name)
    box.setMinimumContentsLength(10)
    box.setSizeAdjustPolicy(
        QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon
    )
    box.setProperty("optional", optional)
    return box


def _unit_box(name: str, units) -> QtWidgets.QComboBox:
    box = QtWidgets.QComboBox(objectName=name)
    for unit in units:
        box.addItem(UNIT_TITLES.get(unit, unit), unit)
    return box


def choose(box: QtWidgets.QComboBox, column: int) -> None:
    """Select column ``column`` (from 0, or NOT_IN_FILE / NO_TIME_COLUMN) in ``box``."""
    box.setCurrentIndex(max(0, box.findData(column)))


class ColumnsBox(QtWidgets.QGroupBox):
    """One row a sensor: for each axis its letter, a sign and a column; the unit last. A column
    box's data is the column's index from 0, or NOT_IN_FILE (NO_TIME_COLUMN for the time)."""

    def __init__(self, parent=None):
        super().__init__("Columns", parent)
        grid = QtWidgets.QGridLayout(self)
        unit_column = 13

        def axis_label(text: str, row: int, axis: int) -> None:
            grid.addWidget(
                QtWidgets.QLabel(f"<b>{text}</b>"),
                row,
                1 + 3 * axis,
                QtCore.Qt.AlignmentFlag.AlignRight,
            )

        self.time_column = _column_box("time-column", optional=False)
        self.time_unit = _unit_box("time-unit", TIME_UNITS)
        self.rate_box = QtWidgets.QDoubleSpinBox(
            objectName="rate-hz",
            minimum=0.01,
            maximum=100000.0,
            decimals=2,
            value=100.0,
            suffix=" Hz",
        )
        self.rate_box.setToolTip("The sampling rate, for a file without a time column")
        grid.addWidget(QtWidgets.QLabel("Time"), 0, 0)
        grid.addWidget(self.time_column, 0, 3)
        grid.addWidget(
            QtWidgets.QLabel("without a time column, a fixed rate"),
            0,
            4,
            1,
            5,
            QtCore.Qt.AlignmentFlag.AlignRight,
        )
        grid.addWidget(self.rate_box, 0, 9)
        grid.addWidget(self.time_unit, 0, unit_column)
        self.time_column.currentIndexChanged.connect(self._on_time_column)
        self.axes, self.signs, self.units = {}, {}, {}
        for row, sensor in enumerate(SENSORS, start=1):
            grid.addWidget(
                QtWidgets.QLabel(SENSOR_TITLES[sensor] + (" (needed)" if sensor == "gyro" else "")),
                row,
                0,
            )
            self.axes[sensor] = [_column_box(f"{sensor}-{a}") for a in "xyz"]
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
            self.units[sensor] = _unit_box(f"{sensor}-unit", UNITS[sensor])
            grid.addWidget(self.units[sensor], row, unit_column)
        grid.addWidget(QtWidgets.QLabel("Reference attitude"), 4, 0)
        self.quat = [_column_box(f"quat-{a}") for a in "wxyz"]
        for i, column_box in enumerate(self.quat):
            axis_label("wxyz"[i], 4, i)
            grid.addWidget(column_box, 4, 2 + 3 * i, 1, 2)
        self.frame_box = QtWidgets.QComboBox(objectName="reference-frame")
        self.frame_box.addItem("motion capture (aligned when scored)", "other")
        self.frame_box.addItem("already sensor→ENU", "enu")
        grid.addWidget(self.frame_box, 4, unit_column)
        grid.addWidget(QtWidgets.QLabel("Reference position"), 5, 0)
        self.pos = [_column_box(f"pos-{a}") for a in "xyz"]
        for i, column_box in enumerate(self.pos):
            axis_label("xyz"[i], 5, i)
            grid.addWidget(column_box, 5, 2 + 3 * i, 1, 2)
        self.pos_unit = _unit_box("pos-unit", ("m", "mm"))
        grid.addWidget(self.pos_unit, 5, unit_column)
        for column in (3, 6, 9, 12):
            grid.setColumnStretch(column, 1)
        grid.setColumnMinimumWidth(unit_column - 1, 16)
        note = QtWidgets.QLabel(
            "The columns chosen for x, y, z are the sensor's own axes in that order (a sign "
            "flips one); the reference quaternion turns sensor into world, w first. A reference "
            "position needs the attitude too. Units are picked on the right."
        )
        note.setWordWrap(True)
        note.setStyleSheet("color:#666;")
        grid.addWidget(note, 6, 0, 1, unit_column + 1)

    def set_names(self, names: list[str]) -> None:
        """Offer the file's columns (``names``, in file order) in every column box."""
        boxes = [
            self.time_column,
            *(b for axes in self.axes.values() for b in axes),
            *self.quat,
            *self.pos,
        ]
        for box in boxes:
            box.blockSignals(True)
            box.clear()
            if box is self.time_column:
                box.addItem("none: a fixed rate", NO_TIME_COLUMN)
            else:
                box.addItem("—", NOT_IN_FILE)
            for j, name in enumerate(names):
                box.addItem(name if name == str(j + 1) else f"{j + 1}: {name}", j)
            box.blockSignals(False)
        self._on_time_column()

    def apply_guess(self, guess) -> None:
        """Show ``guess`` (a ``imuscope.core.logs.column_guess.guess_mapping`` result)."""
        choose(self.time_column, NO_TIME_COLUMN if guess.time is None else guess.time)
        self.time_unit.setCurrentIndex(max(0, self.time_unit.findData(guess.time_unit)))
        for sensor in SENSORS:
            columns, unit = guess.sensors.get(sensor, ([NOT_IN_FILE] * 3, UNITS[sensor][0]))
            for box, column in zip(self.axes[sensor], columns):
                choose(box, column)
            self.units[sensor].setCurrentIndex(max(0, self.units[sensor].findData(unit)))
        for boxes, columns in (
            (self.quat, guess.quat or [NOT_IN_FILE] * 4),
            (self.pos, guess.pos or [NOT_IN_FILE] * 3),
        ):
            for box, column in zip(boxes, columns):
                choose(box, column)
        self.pos_unit.setCurrentIndex(max(0, self.pos_unit.findData(guess.pos_unit)))

    def _on_time_column(self) -> None:
        fixed = self.time_column.currentData() == NO_TIME_COLUMN
        self.rate_box.setEnabled(fixed)
        self.time_unit.setEnabled(not fixed)

    def map_fields(self, reference, path) -> dict:
        """The column map's "time", sensor and "reference" entries the widgets describe (not yet
        validated); ``reference(index)`` says how the map names column ``index`` (from 0).
        Raises LogFormatError on ``path`` when a choice is incomplete."""

        def columns(boxes, what: str) -> list | None:
            chosen = [box.currentData() for box in boxes]
            if all(c == NOT_IN_FILE for c in chosen):
                return None
            if NOT_IN_FILE in chosen:
                raise LogFormatError(path, f"choose a column for every axis of the {what}, or none")
            return [reference(c) for c in chosen]

        record = {}
        if self.time_column.currentData() == NO_TIME_COLUMN:
            record["time"] = {"rate_hz": round(self.rate_box.value(), 6)}
        else:
            record["time"] = {
                "column": reference(self.time_column.currentData()),
                "unit": self.time_unit.currentData(),
            }
        for sensor in SENSORS:
            chosen = columns(self.axes[sensor], SENSOR_TITLES[sensor].lower())
            if chosen is None:
                if sensor == "gyro":
                    raise LogFormatError(
                        path, "choose the gyroscope's three columns (every log needs them)"
                    )
                continue
            record[sensor] = {
                "columns": chosen,
                "unit": self.units[sensor].currentData(),
                "signs": [box.currentData() for box in self.signs[sensor]],
            }
        quat = columns(self.quat, "reference attitude")
        pos = columns(self.pos, "reference position")
        if pos is not None and quat is None:
            raise LogFormatError(
                path, "a reference position needs the reference attitude's columns too"
            )
        if quat is not None:
            record["reference"] = {"quat": quat, "frame": self.frame_box.currentData()}
            if pos is not None:
                record["reference"].update(pos=pos, pos_unit=self.pos_unit.currentData())
        return record

    def show_fields(self, record: dict, index) -> None:
        """Show the column map ``record``'s choices; ``index(reference)`` is the column (from 0, or
        NOT_IN_FILE) the map's name or number refers to."""
        time = record.get("time", {})
        choose(self.time_column, NO_TIME_COLUMN if "rate_hz" in time else index(time.get("column")))
        if "rate_hz" in time:
            self.rate_box.setValue(float(time["rate_hz"]))
        self.time_unit.setCurrentIndex(max(0, self.time_unit.findData(time.get("unit", "s"))))
        for sensor in SENSORS:
            spec = record.get(sensor)
            for i, box in enumerate(self.axes[sensor]):
                choose(box, index(spec["columns"][i]) if spec else NOT_IN_FILE)
                self.signs[sensor][i].setCurrentIndex(
                    self.signs[sensor][i].findData((spec or {}).get("signs", [1, 1, 1])[i])
                )
            if spec:
                self.units[sensor].setCurrentIndex(
                    max(0, self.units[sensor].findData(spec["unit"]))
                )
        ref = record.get("reference") or {}
        for boxes, key in ((self.quat, "quat"), (self.pos, "pos")):
            for i, box in enumerate(boxes):
                choose(box, index(ref[key][i]) if key in ref else NOT_IN_FILE)
        self.frame_box.setCurrentIndex(max(0, self.frame_box.findData(ref.get("frame", "other"))))
        self.pos_unit.setCurrentIndex(max(0, self.pos_unit.findData(ref.get("pos_unit", "m"))))
