"""Replay → Tune an engine…: which values of one parameter to score the loaded log with.

An engine (or the stationary detector's preset), one of its parameters and the values to try (a suggestion around the value in force:
¼×, ½×, 1×, 2×, 4× of a number, both states of a switch). OK checks them as ``imuscope score
--sweep`` does and keeps the specs to score (``specs``).
"""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.core.params import Parameter

FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
DETECTOR_PREFIX = "stationary detector: "  # an owner that is a detector preset, not an engine


def suggested_values(parameter: Parameter, value) -> str:
    """Values to try around ``value`` (in the parameter's range, each once): "2.5,5,10,20,40"."""
    if parameter.kind is bool:
        return "true,false"
    tried = []
    for factor in FACTORS:
        candidate = parameter.kind(value * factor) if value else parameter.kind(factor)
        low = parameter.minimum if parameter.minimum is not None else candidate
        high = parameter.maximum if parameter.maximum is not None else candidate
        candidate = min(max(candidate, low), high)
        if candidate not in tried:
            tried.append(candidate)
    return ",".join(parameter.value_text(v) for v in tried)


class TuneDialog(QtWidgets.QDialog):
    def __init__(
        self,
        parameters_by_engine: dict,
        values_by_engine: dict,
        current: str,
        parent=None,
        listed_logs: int = 1,
    ):
        """``values_by_engine``: the values in force (engine → {parameter: value}), the
        suggestion's centre and what the other parameters keep while one is swept;
        ``listed_logs``: how many logs the Replay bar lists (more than one: they can all be scored)."""
        super().__init__(parent)
        self.setWindowTitle("Tune an engine")
        self._parameters = {name: params for name, params in parameters_by_engine.items() if params}
        self._values = values_by_engine or {}
        self.specs: list[
            str
        ] = []  # the engine specs to score ([] for a detector: the engine in use)
        self.detectors: list = [
            None
        ]  # the detector specs to score each with (None: the one in use)
        layout = QtWidgets.QFormLayout(self)
        self.engine_box = QtWidgets.QComboBox()
        for name in self._parameters:
            self.engine_box.addItem(name, name)
        self.parameter_box = QtWidgets.QComboBox()
        self.values_edit = QtWidgets.QLineEdit()
        self.message = QtWidgets.QLabel("", wordWrap=True)
        self.message.setStyleSheet("color: #b00020")
        layout.addRow("Engine", self.engine_box)
        layout.addRow("Parameter", self.parameter_box)
        layout.addRow("Values", self.values_edit)
        self.every_log_box = QtWidgets.QCheckBox(
            f"on every listed log ({listed_logs}), each value's mean"
        )
        self.every_log_box.setToolTip(
            "A value chosen on one trial may not hold on the next: score each on them all"
        )
        self.every_log_box.setVisible(listed_logs > 1)
        self.can_score_every_log = listed_logs > 1
        layout.addRow("", self.every_log_box)
        layout.addRow(self.message)
        buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        buttons.button(QtWidgets.QDialogButtonBox.StandardButton.Ok).setText("Score them")
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout.addRow(buttons)
        self.engine_box.currentIndexChanged.connect(self._fill_parameters)
        self.parameter_box.currentIndexChanged.connect(self._suggest)
        self.engine_box.setCurrentIndex(max(0, self.engine_box.findData(current)))
        self._fill_parameters()
        self.resize(480, 0)

    @property
    def on_every_log(self) -> bool:
        """Score the values on every listed log (asked for, and more than one is listed)."""
        return self.can_score_every_log and self.every_log_box.isChecked()

    @property
    def engine(self) -> str:
        return self.engine_box.currentData()

    def choose(self, engine: str, parameter: str, values: str | None = None) -> None:
        """Pick ``engine`` and ``parameter`` (and type ``values``), as a user would."""
        self.engine_box.setCurrentIndex(self.engine_box.findData(engine))
        self.parameter_box.setCurrentIndex(self.parameter_box.findData(parameter))
        if values is not None:
            self.values_edit.setText(values)

    def accept(self) -> None:
        from imuscope.core.fusion import engine_spec
        from imuscope.core.fusion.registry import sweep_specs

        sweep = f"{self.parameter_box.currentData()}={self.values_edit.text()}"
        try:
            if self.engine.startswith(DETECTOR_PREFIX):
                from imuscope.core.motion.zupt import detector_spec, detector_sweep

                preset = self.engine[len(DETECTOR_PREFIX) :]
                self.specs, self.detectors = (
                    [],
                    detector_sweep(detector_spec(preset, self._values.get(self.engine)), [sweep]),
                )
            else:
                base = engine_spec(self.engine, self._values.get(self.engine, {}))
                self.specs, self.detectors = sweep_specs([base], [sweep], offline=True), [None]
        except ValueError as exc:
            self.message.setText(str(exc))
            return
        super().accept()

    def swept_values(self) -> list[float]:
        """The value on each row to be scored (after OK), in the rows' order, as numbers."""
        from imuscope.core.fusion import parse_engine_spec
        from imuscope.core.motion.zupt import parse_detector_spec

        name = self.parameter_box.currentData()
        parameter = next(p for p in self._parameters[self.engine] if p.name == name)
        if self.engine.startswith(DETECTOR_PREFIX):
            rows = [parse_detector_spec(spec)[1] for spec in self.detectors]
        else:
            rows = [parse_engine_spec(spec, offline=True)[1] for spec in self.specs]
        return [float(row.get(name, parameter.default)) for row in rows]

    def _fill_parameters(self) -> None:
        self.parameter_box.blockSignals(True)
        self.parameter_box.clear()
        for parameter in self._parameters.get(self.engine, ()):
            self.parameter_box.addItem(parameter.name, parameter.name)
            self.parameter_box.setItemData(
                self.parameter_box.count() - 1,
                parameter.description,
                QtCore.Qt.ItemDataRole.ToolTipRole,
            )
        self.parameter_box.blockSignals(False)
        self._suggest()

    def _suggest(self) -> None:
        name = self.parameter_box.currentData()
        parameter = next((p for p in self._parameters.get(self.engine, ()) if p.name == name), None)
        if parameter is None:
            return
        value = self._values.get(self.engine, {}).get(parameter.name, parameter.default)
        self.values_edit.setText(suggested_values(parameter, value))
        self.message.setText("")
