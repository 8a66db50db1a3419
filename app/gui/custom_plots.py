"""View → Plots: the plots shown, and plots of one's own from any channels of the others (a part).

The channels of different plots side by side against one time axis: a gyro axis beside the
yaw it turns, |B| beside the heading error, the detector's statistics beside the velocity. A plot
of one's own is drawn, read out, listed in a range's statistics, shown or hidden like the
others, and remembered (``settings.custom_plots``); Remove takes it away.
"""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.core.session.plot_table import (
    CUSTOM_KEY_PREFIX,
    TITLE_MAX_CHARS,
    channel_choices,
    custom_key,
    custom_plot_spec,
)


class NewPlotDialog(QtWidgets.QDialog):
    """A title and the channels to draw, ticked in a tree grouped by their plots."""

    def __init__(self, taken_titles, parent=None):
        super().__init__(parent)
        self.setWindowTitle("New plot")
        self._taken = {t.casefold() for t in taken_titles}
        layout = QtWidgets.QVBoxLayout(self)
        form = QtWidgets.QFormLayout()
        self.title_edit = QtWidgets.QLineEdit(
            placeholderText="e.g. Yaw and its rate", maxLength=TITLE_MAX_CHARS
        )
        form.addRow("Title", self.title_edit)
        layout.addLayout(form)
        self.tree = QtWidgets.QTreeWidget(headerHidden=True)
        self.items: dict[str, QtWidgets.QTreeWidgetItem] = {}  # display-frame column → its item
        groups: dict[str, QtWidgets.QTreeWidgetItem] = {}
        for spec, channel in channel_choices():
            if spec.key not in groups:
                groups[spec.key] = QtWidgets.QTreeWidgetItem(self.tree, [spec.title])
                groups[spec.key].setFlags(QtCore.Qt.ItemFlag.ItemIsEnabled)
            item = QtWidgets.QTreeWidgetItem(
                groups[spec.key], [channel.label + (f" ({spec.unit})" if spec.unit else "")]
            )
            item.setCheckState(0, QtCore.Qt.CheckState.Unchecked)
            self.items[channel.column] = item
        layout.addWidget(self.tree, 1)
        self.message = QtWidgets.QLabel("", wordWrap=True)
        self.message.setStyleSheet("color: #b00020")
        layout.addWidget(self.message)
        buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout.addWidget(buttons)
        self.resize(420, 560)

    def choose(self, title: str, columns) -> None:
        """Fill in ``title`` and tick ``columns``, as a user would."""
        self.title_edit.setText(title)
        for column in columns:
            self.items[column].setCheckState(0, QtCore.Qt.CheckState.Checked)

    def columns(self) -> list[str]:
        """The ticked channels' columns, in the order the tree lists them."""
        return [
            column
            for column, item in self.items.items()
            if item.checkState(0) == QtCore.Qt.CheckState.Checked
        ]

    def problem(self) -> str:
        """Why OK cannot take it yet ('' when it can)."""
        title = " ".join(self.title_edit.text().split())
        if not title:
            return "Give the plot a title."
        if title.casefold() in self._taken:
            return f"A plot is already called {title!r}."
        if not self.columns():
            return "Tick at least one channel."
        return ""

    def accept(self) -> None:
        problem = self.problem()
        self.message.setText(problem)
        if not problem:
            super().accept()


class PlotChoicePart(QtCore.QObject):
    """View → Plots: which plots the panel shows (``plot_actions``, remembered), and plots of
    one's own (New plot…, Remove plot). ``shown_changed`` after the choice changed."""

    shown_changed = QtCore.Signal()

    def __init__(self, session, parent_widget, plots, new_xy_plot):
        """``plots``: the PlotPanel; ``new_xy_plot()``: what New XY plot… opens."""
        super().__init__(parent_widget)
        self.session, self.plots, self._new_xy_plot = session, plots, new_xy_plot
        self.plot_actions: dict[str, QtGui.QAction] = {}
        self.menu = QtWidgets.QMenu("Plots", parent_widget)
        self._add_remembered_plots()
        settings = session.settings
        plots.show_plots(
            [spec.key for spec in plots.specs if spec.key not in settings.hidden_plots]
        )
        self._fill_menu()

    def _add_remembered_plots(self) -> None:
        """The plots of one's own from the settings (one whose channels are all unknown now is dropped)."""
        settings = self.session.settings
        for entry in list(settings.custom_plots):
            try:
                self.plots.add_plot(custom_plot_spec(entry["title"], entry["columns"]), shown=False)
            except ValueError:
                settings.custom_plots.remove(entry)

    def _fill_menu(self) -> None:
        """One check per plot (the others share the room), New plot…, Show all."""
        menu = self.menu
        menu.clear()
        self.plot_actions = {}
        for spec in self.plots.specs:
            action = menu.addAction(spec.title)
            action.setCheckable(True)
            action.setChecked(spec.key in self.plots.wanted_keys)
            action.toggled.connect(
                lambda checked: self.show_plots(
                    [key for key, choice in self.plot_actions.items() if choice.isChecked()]
                )
            )
            self.plot_actions[spec.key] = action
        menu.addSeparator()
        menu.addAction("New plot…", lambda: self.new_plot())
        menu.addAction("New XY plot…", lambda: self._new_xy_plot())
        customs = [spec for spec in self.plots.specs if spec.key.startswith(CUSTOM_KEY_PREFIX)]
        if customs:
            remove = menu.addMenu("Remove plot")
            for spec in customs:
                remove.addAction(spec.title, lambda key=spec.key: self.remove_custom_plot(key))
        menu.addAction("Show all", lambda: self.show_plots(list(self.plot_actions)))

    def show_plots(self, keys) -> None:
        """Show the plots ``keys`` (the last one chosen cannot be unchosen), remembered; a plot
        that needs a ground truth shows once a log with one is loaded."""
        self.plots.show_plots(list(keys) or self.plots.wanted_keys)
        shown = set(self.plots.wanted_keys)
        for key, action in self.plot_actions.items():
            action.blockSignals(True)
            action.setChecked(key in shown)
            action.blockSignals(False)
        self.session.settings.hidden_plots = [
            spec.key for spec in self.plots.specs if spec.key not in shown
        ]
        self.shown_changed.emit()

    def new_plot(self):
        """View → Plots → New plot…: ask for a title and channels; OK adds the plot."""
        dialog = NewPlotDialog(
            [spec.title for spec in self.plots.specs], self.session.dialog_parent
        )
        dialog.accepted.connect(
            lambda: self.add_custom_plot(dialog.title_edit.text(), dialog.columns())
        )
        self.new_plot_dialog = dialog
        dialog.open()
        return dialog

    def add_custom_plot(self, title: str, columns) -> str:
        """Add (or replace) the plot ``title`` of ``columns``, shown and remembered; its key."""
        spec = custom_plot_spec(title, columns)
        self.plots.add_plot(spec)
        settings = self.session.settings
        settings.custom_plots = [
            entry for entry in settings.custom_plots if custom_key(entry["title"]) != spec.key
        ]
        settings.custom_plots.append(
            {"title": spec.title, "columns": [c.column for c in spec.channels]}
        )
        self._fill_menu()
        self.show_plots(self.plots.wanted_keys)
        return spec.key

    def remove_custom_plot(self, key: str) -> None:
        """Take a plot of one's own away for good."""
        self.plots.remove_plot(key)
        settings = self.session.settings
        settings.custom_plots = [
            entry for entry in settings.custom_plots if custom_key(entry["title"]) != key
        ]
        self._fill_menu()
        self.show_plots(self.plots.wanted_keys)

    def apply_setup(self, setup: dict) -> None:
        """A setup file's plots of one's own in place of these, and its hidden plots."""
        if "custom_plots" in setup:
            for key in [
                spec.key for spec in self.plots.specs if spec.key.startswith(CUSTOM_KEY_PREFIX)
            ]:
                self.remove_custom_plot(key)
            for entry in setup["custom_plots"]:
                try:
                    self.add_custom_plot(entry["title"], entry["columns"])
                except ValueError:
                    continue  # its channels are unknown here
        if "hidden_plots" in setup:
            hidden = set(setup["hidden_plots"])
            self.show_plots([spec.key for spec in self.plots.specs if spec.key not in hidden])
