"""A dialog that sets parameters (``imuscope.core.params``) of several owners: Device → Engine
parameters… (an owner per engine) and ZUPT → Detector thresholds… (one per preset).

One owner at a time (the picker at the top starts on the one in use): a row per parameter with
its value, its range and what it does; a changed value's name is bold. Values are read with the
same parser as the command line's ``NAME:PARAM=VALUE``, so a wrong one gets its message and OK
waits until it is mended. OK (or Apply, which leaves the dialog open) hands back every owner's
changed values; the window stores them and reprocesses what they change.
"""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.core.params import Parameter, changed_values

ERROR_STYLE = "color: #b00020"


class ParametersDialog(QtWidgets.QDialog):
    applied = QtCore.Signal(dict)  # Apply or OK: every owner's changed values (values_by_owner)

    def __init__(
        self,
        title: str,
        owner_label: str,
        parameters_by_owner: dict[str, tuple[Parameter, ...]],
        values_by_owner: dict,
        current: str,
        descriptions: dict[str, str] | None = None,
        parent=None,
    ):
        """``parameters_by_owner``: owner (an engine, a preset) → its parameters;
        ``values_by_owner``: what the user set before (owner → {parameter: value}); ``current``:
        the owner shown first; ``owner_label`` names the picker ("Engine", "Preset")."""
        super().__init__(parent)
        self.setWindowTitle(title)
        self._parameters = dict(parameters_by_owner)
        self._descriptions = dict(descriptions or {})
        self._values = {name: dict(values) for name, values in (values_by_owner or {}).items()}
        self._editors: dict[str, QtWidgets.QWidget] = {}
        self._labels: dict[str, QtWidgets.QLabel] = {}
        self._errors: dict[str, str] = {}

        layout = QtWidgets.QVBoxLayout(self)
        top = QtWidgets.QHBoxLayout()
        top.addWidget(QtWidgets.QLabel(owner_label))
        self.owner_box = QtWidgets.QComboBox()
        for name in self._parameters:
            self.owner_box.addItem(name, name)
        top.addWidget(self.owner_box)
        top.addStretch(1)
        layout.addLayout(top)
        self.about = QtWidgets.QLabel("", wordWrap=True)
        layout.addWidget(self.about)
        self.scroll = QtWidgets.QScrollArea(widgetResizable=True)
        self.scroll.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        layout.addWidget(self.scroll, 1)
        self.message = QtWidgets.QLabel("", wordWrap=True)
        self.message.setStyleSheet(ERROR_STYLE)
        layout.addWidget(self.message)
        self.buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Apply
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        # Apply: in force at once, the dialog stays open (tuning live while watching the plots)
        self.buttons.button(QtWidgets.QDialogButtonBox.StandardButton.Apply).clicked.connect(
            self.apply
        )
        self.defaults_button = self.buttons.addButton(
            "Restore defaults", QtWidgets.QDialogButtonBox.ButtonRole.ResetRole
        )
        self.defaults_button.clicked.connect(self.restore_defaults)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        layout.addWidget(self.buttons)

        self.owner_box.currentIndexChanged.connect(self._on_owner_changed)
        index = max(0, self.owner_box.findData(current))
        self.owner_box.setCurrentIndex(index)
        self._show(self.owner_box.itemData(index))
        self.resize(860, 560)

    # ------------------------------------------------------------------ what it hands back
    @property
    def owner(self) -> str:
        """The owner shown (an engine, a preset)."""
        return self.owner_box.currentData()

    def values_by_owner(self) -> dict:
        """Owner → {parameter: value} for every owner with a value off its default."""
        out = {}
        for name, values in self._values.items():
            changed = changed_values(self._parameters.get(name, ()), values)
            if changed:
                out[name] = changed
        return out

    def set_text(self, name: str, text: str) -> None:
        """Type ``text`` into parameter ``name``'s field (a checkbox takes true/false), as a user would."""
        editor = self._editors[name]
        if isinstance(editor, QtWidgets.QCheckBox):
            editor.setChecked(text.strip().lower() in ("1", "true", "yes", "on"))
        else:
            editor.setText(text)
            editor.editingFinished.emit()

    def apply(self) -> bool:
        """Hand the values over (``applied``) and stay open; False while a value is wrong."""
        if self._errors:
            return False  # the message says what to mend
        self.applied.emit(self.values_by_owner())
        return True

    def accept(self) -> None:
        if self.apply():
            super().accept()

    def restore_defaults(self) -> None:
        """Every parameter of the owner shown back to its default."""
        self._values.pop(self.owner, None)
        self._show(self.owner)

    # ------------------------------------------------------------------ the form
    def _on_owner_changed(self, index: int) -> None:
        self._show(self.owner_box.itemData(index))

    def _show(self, name: str) -> None:
        self._editors, self._labels, self._errors = {}, {}, {}
        self.message.setText("")  # a wrong value left in the owner shown before is dropped with it
        for button in (
            QtWidgets.QDialogButtonBox.StandardButton.Ok,
            QtWidgets.QDialogButtonBox.StandardButton.Apply,
        ):
            self.buttons.button(button).setEnabled(True)
        parameters = self._parameters.get(name, ())
        self.about.setText(self._descriptions.get(name, ""))
        form = QtWidgets.QWidget()
        grid = QtWidgets.QGridLayout(form)
        grid.setColumnStretch(2, 1)
        values = self._values.get(name, {})
        for row, parameter in enumerate(parameters):
            label = QtWidgets.QLabel(parameter.name, toolTip=parameter.description)
            value = values.get(parameter.name, parameter.default)
            if parameter.kind is bool:
                editor = QtWidgets.QCheckBox(toolTip=parameter.description)
                editor.setChecked(bool(value))
                editor.toggled.connect(lambda checked, p=parameter: self._set(p, checked))
            else:
                editor = QtWidgets.QLineEdit(
                    parameter.value_text(value), toolTip=parameter.description
                )
                editor.setPlaceholderText(parameter.value_text(parameter.default))
                editor.setMaximumWidth(120)
                editor.editingFinished.connect(lambda p=parameter, e=editor: self._read(p, e))
            unit = QtWidgets.QLabel(parameter.unit)
            help_text = QtWidgets.QLabel(
                f"{parameter.description} (default {parameter.value_text(parameter.default)}"
                f"{' ' + parameter.unit if parameter.unit else ''}; {parameter.range_text()})",
                wordWrap=True,
            )
            help_text.setStyleSheet("color: palette(dark)")
            grid.addWidget(label, row, 0)
            cell = QtWidgets.QHBoxLayout()
            cell.addWidget(editor)
            cell.addWidget(unit)
            grid.addLayout(cell, row, 1)
            grid.addWidget(help_text, row, 2)
            self._editors[parameter.name] = editor
            self._labels[parameter.name] = label
            self._mark(parameter, value)
        if not parameters:
            grid.addWidget(QtWidgets.QLabel("Nothing to set here."), 0, 0)
        grid.setRowStretch(len(parameters) + 1, 1)
        self.scroll.setWidget(form)
        self.defaults_button.setEnabled(bool(parameters))

    def _read(self, parameter: Parameter, editor: QtWidgets.QLineEdit) -> None:
        text = editor.text().strip() or parameter.value_text(parameter.default)
        try:
            value = parameter.parse(text)
        except ValueError as exc:
            self._errors[parameter.name] = str(exc)
            editor.setStyleSheet(f"QLineEdit {{ {ERROR_STYLE} }}")
        else:
            self._errors.pop(parameter.name, None)
            editor.setStyleSheet("")
            self._set(parameter, value)
        self.message.setText("; ".join(self._errors.values()))
        for button in (
            QtWidgets.QDialogButtonBox.StandardButton.Ok,
            QtWidgets.QDialogButtonBox.StandardButton.Apply,
        ):
            self.buttons.button(button).setEnabled(not self._errors)

    def _set(self, parameter: Parameter, value) -> None:
        values = self._values.setdefault(self.owner, {})
        values[parameter.name] = value
        self._mark(parameter, value)

    def _mark(self, parameter: Parameter, value) -> None:
        font = self._labels[parameter.name].font()
        font.setBold(value != parameter.default)
        self._labels[parameter.name].setFont(font)
