"""View → Plots → New XY plot…: one channel against another, in a window of its own (a part).

What a time axis hides: the map of a trajectory (pos N against pos E, on equal scales, the
reference dashed beside it when the log has one), the compass's x against its y (the raw
readings dashed: the hard-iron circle off the origin, the corrected ones centred on it), a
velocity against an acceleration. It draws what the time plots show: on a replay their time
window (or, ticked, the whole log), with a dot at the cursor; live, the plot window's newest
seconds, with a dot at the newest sample. The markers (of the log, or of the recording in
progress) are drawn where they were set. Any number can be open. The open ones are remembered (``settings.xy_plots``, and
in a setup file) and open again with the window; closing one forgets it.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.plot_overlays import MARKER_COLOUR
from imuscope.app.gui.uncertainty_view import XYUncertainty
from imuscope.core.session.plot_table import CHANNEL_PREFIXES, channel_choices

XY_REFRESH_MS = 100  # an XY window is redrawn at most this often (it draws at most MAX_XY_POINTS)
MAX_XY_POINTS = 2000
XY_COLOUR = "#4a90e2"
COMPANION_COLOUR = "#c0c0c0"
DOT_COLOUR = "#f4d35e"
# a channel drawn dashed beside the chosen one when both axes have it: the reference beside the
# estimate, the raw compass beside the corrected one
XY_COMPANIONS = {
    "pos_m_": ("true_pos_m_", "reference", "estimate"),
    "mag_gauss_": ("mag_raw_gauss_", "raw", "corrected"),
}


def xy_channels() -> dict[str, tuple[str, str]]:
    """Display-frame column → (name, unit) of every channel an XY plot may take ("pos E", "m")."""
    return {
        channel.column: (
            f"{CHANNEL_PREFIXES.get(spec.key, spec.key)} {channel.label}".strip(),
            spec.unit,
        )
        for spec, channel in channel_choices()
    }


def companion_columns(x_column: str, y_column: str) -> tuple[str, str, str] | None:
    """(x, y, what it is, what the chosen pair is) of the channel pair drawn dashed beside
    ``x_column`` / ``y_column``, or None."""
    for prefix, (other, what, chosen) in XY_COMPANIONS.items():
        if x_column.startswith(prefix) and y_column.startswith(prefix):
            return other + x_column[len(prefix) :], other + y_column[len(prefix) :], what, chosen
    return None


def thinned(count: int) -> slice:
    """Every k-th of ``count`` samples, at most MAX_XY_POINTS of them (the newest kept)."""
    step = max(1, -(-count // MAX_XY_POINTS))
    return slice((count - 1) % step, count, step)


class NewXYPlotDialog(QtWidgets.QDialog):
    """The channel across (X) and the channel up (Y), and whether their scales are equal."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setWindowTitle("New XY plot")
        self.channels = xy_channels()
        form = QtWidgets.QFormLayout(self)
        self.x_box, self.y_box = QtWidgets.QComboBox(), QtWidgets.QComboBox()
        for box in (self.x_box, self.y_box):
            for column, (name, unit) in self.channels.items():
                box.addItem(name + (f" ({unit})" if unit else ""), column)
            box.currentIndexChanged.connect(self._suggest_scales)
        self.equal_box = QtWidgets.QCheckBox("Equal scales (a metre across is a metre up)")
        form.addRow("Across (X)", self.x_box)
        form.addRow("Up (Y)", self.y_box)
        form.addRow("", self.equal_box)
        buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)
        self.choose("pos_m_x", "pos_m_y")  # the map: north against east

    def choose(self, x_column: str, y_column: str, equal: bool | None = None) -> None:
        """Pick the two channels (and the scales), as a user would."""
        self.x_box.setCurrentIndex(self.x_box.findData(x_column))
        self.y_box.setCurrentIndex(self.y_box.findData(y_column))
        if equal is not None:
            self.equal_box.setChecked(equal)

    def chosen(self) -> tuple[str, str, bool]:
        return self.x_box.currentData(), self.y_box.currentData(), self.equal_box.isChecked()

    def _suggest_scales(self) -> None:
        """Equal scales when both channels have one unit (a map, a compass circle)."""
        x, y = self.x_box.currentData(), self.y_box.currentData()
        if x in self.channels and y in self.channels:
            self.equal_box.setChecked(
                bool(self.channels[x][1]) and self.channels[x][1] == self.channels[y][1]
            )


class XYPlotWindow(QtWidgets.QDialog):
    """One channel against another: the stretch on show, a dot at the current sample. Its two
    options (equal scales; on a replay, the whole log rather than the plots' window) are ticked
    in the window and say so with ``options_changed``."""

    options_changed = QtCore.Signal()

    def __init__(self, x_column: str, y_column: str, equal: bool, parent=None, whole: bool = False):
        super().__init__(parent)
        channels = xy_channels()
        self.x_column, self.y_column, self.equal, self.whole = x_column, y_column, equal, whole
        (x_name, x_unit), (y_name, y_unit) = channels[x_column], channels[y_column]
        self.setWindowTitle(f"{y_name} against {x_name}")
        self.resize(520, 520)
        self.companion = companion_columns(x_column, y_column)
        self.plot = pg.PlotWidget()
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        self.plot.setLabel("bottom", x_name, units=None if not x_unit else x_unit)
        self.plot.setLabel("left", y_name, units=None if not y_unit else y_unit)
        self.plot.setAspectLocked(equal)
        self.plot.disableAutoRange()  # ranged by _keep_in_view: auto-ranging every redraw doubled its cost
        if self.companion is not None:  # a legend only where two curves need telling apart
            self.plot.addLegend(offset=(10, 10))
            self.companion_curve = self.plot.plot(
                [],
                [],
                name=self.companion[2],
                pen=pg.mkPen(COMPANION_COLOUR, width=1, style=QtCore.Qt.PenStyle.DashLine),
            )
        self.curve = self.plot.plot(
            [],
            [],
            name=None if self.companion is None else self.companion[3],
            pen=pg.mkPen(XY_COLOUR, width=1),
        )  # a wide pen costs Qt's raster painter several times more
        self.dot = pg.ScatterPlotItem(size=11, brush=pg.mkBrush(DOT_COLOUR), pen=pg.mkPen("k"))
        self.plot.addItem(self.dot)
        # the markers where they were set: on a map, the spot of "turn left"
        self.marker_dots = pg.ScatterPlotItem(
            size=7, symbol="d", brush=pg.mkBrush(MARKER_COLOUR), pen=None
        )
        self.plot.addItem(self.marker_dots)
        self.marker_points: list[tuple[float, float, str]] = []
        self._marker_labels: list = []
        self.uncertainty = XYUncertainty(self.plot, x_column, y_column)  # a map: the INS's 2σ band
        self.span_label = QtWidgets.QLabel("")
        self.equal_box = QtWidgets.QCheckBox("Equal scales", checked=equal, toggled=self._on_equal)
        self.whole_box = QtWidgets.QCheckBox(
            "Whole log",
            checked=whole,
            toggled=self._on_whole,
            toolTip="On a replay, the whole log rather than what the time plots show",
        )
        options = QtWidgets.QHBoxLayout()
        options.addWidget(self.span_label, 1)
        options.addWidget(self.equal_box)
        options.addWidget(self.whole_box)
        layout = QtWidgets.QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(self.plot, 1)
        layout.addLayout(options)
        self._shown_key = None
        self.current_point: tuple[float, float] | None = None

    def _on_equal(self, checked: bool) -> None:
        self.equal = bool(checked)
        self.plot.setAspectLocked(self.equal)
        self._shown_key = None  # ranged again on the next refresh
        self.options_changed.emit()

    def _on_whole(self, checked: bool) -> None:
        self.whole = bool(checked)
        self._shown_key = None
        self.options_changed.emit()

    def show_samples(self, key, column, rows: slice, current: int | None, span_text: str) -> None:
        """Draw ``column(name)[rows]`` of the X and Y channels (and the companion pair), the dot at
        sample ``current``. ``key`` names the stretch: the same one is not drawn again, only the
        dot moves (a replay playing within the plots' window)."""
        redrawn = key != self._shown_key
        if redrawn:
            self._shown_key = key
            x, y = column(self.x_column)[rows], column(self.y_column)[rows]
            keep = thinned(len(x))
            self.curve.setData(x[keep], y[keep], connect="finite")
            if self.companion is not None:
                cx, cy = column(self.companion[0])[rows], column(self.companion[1])[rows]
                self.companion_curve.setData(cx[keep], cy[keep], connect="finite")
                x, y = np.concatenate([x, cx]), np.concatenate([y, cy])
            self._keep_in_view(x, y)
            self.span_label.setText(span_text)
        at = (
            None
            if current is None
            else (float(column(self.x_column)[current]), float(column(self.y_column)[current]))
        )
        if at != self.current_point or redrawn:
            self.uncertainty.show(column, rows, current)
        if at != self.current_point:
            self.dot.setData([] if at is None or not np.isfinite(at).all() else [{"pos": at}])
            self.current_point = at

    def show_markers(self, points: list[tuple[float, float, str]]) -> None:
        """A diamond and a label at each marker's (x, y); the same points are not drawn twice."""
        points = [(x, y, label) for x, y, label in points if np.isfinite(x) and np.isfinite(y)]
        if points == self.marker_points:
            return
        self.marker_points = points
        for item in self._marker_labels:
            self.plot.removeItem(item)
        self._marker_labels = []
        self.marker_dots.setData([x for x, _, _ in points], [y for _, y, _ in points])
        for x, y, label in points:
            text = pg.TextItem(label, color=MARKER_COLOUR, anchor=(0, 1))
            text.setPos(x, y)
            self.plot.addItem(text)
            self._marker_labels.append(text)

    def _keep_in_view(self, x: np.ndarray, y: np.ndarray) -> None:
        """Range the view anew only when the data leaves it, or fills less than a third of it
        both ways (with equal scales one way is always wider than the data), with a tenth of
        margin: a range change re-lays both axes."""
        known = np.isfinite(x) & np.isfinite(y)
        if not known.any():
            return
        x, y = x[known], y[known]
        low, high = np.array([x.min(), y.min()]), np.array([x.max(), y.max()])
        (x0, x1), (y0, y1) = self.plot.viewRange()
        view_low, view_high = np.array([x0, y0]), np.array([x1, y1])
        extent = np.maximum(high - low, 1e-9)
        inside = (low >= view_low).all() and (high <= view_high).all()
        if inside and not ((view_high - view_low) > 3 * extent).all():
            return
        margin = 0.1 * extent
        self.plot.setRange(
            xRange=(low[0] - margin[0], high[0] + margin[0]),
            yRange=(low[1] - margin[1], high[1] + margin[1]),
            padding=0,
        )


class XYPlotsPart(QtCore.QObject):
    """The open XY plot windows (``xy_plots``) and their refresh timer."""

    def __init__(self, session, parent_widget, plots, markers_shown):
        """``plots``: the time plots (their window is drawn); ``markers_shown()``: the markers of
        the log or of the recording in progress (imuscope.core.logs.markers.Marker)."""
        super().__init__(parent_widget)
        self.session, self.plots, self._markers_shown = session, plots, markers_shown
        self.xy_plots: list[XYPlotWindow] = []
        self._xy_timer: QtCore.QTimer | None = None

    def new_xy_plot(self) -> NewXYPlotDialog:
        """View → Plots → New XY plot…: ask for the two channels; OK opens the window."""
        dialog = NewXYPlotDialog(self.session.dialog_parent)
        dialog.accepted.connect(lambda: self.open_xy_plot(*dialog.chosen()))
        self.new_xy_dialog = dialog
        dialog.open()
        return dialog

    def open_xy_plot(
        self, x_column: str, y_column: str, equal: bool = True, whole: bool = False
    ) -> XYPlotWindow:
        """The XY plot of ``y_column`` against ``x_column`` (display-frame columns), opened and
        remembered; one already open for the pair comes to the front instead."""
        known = xy_channels()
        for column in (x_column, y_column):
            if column not in known:
                raise ValueError(f"no channel {column!r} for an XY plot")
        for window in self.xy_plots:
            if (window.x_column, window.y_column) == (x_column, y_column):
                window.raise_()
                return window
        window = XYPlotWindow(x_column, y_column, equal, self.session.dialog_parent, whole=whole)
        window.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose)
        window.options_changed.connect(self._remember_xy_plots)
        window.options_changed.connect(self._refresh_xy_plots)
        # closed by the user (not destroyed with the main window, whose timer goes first)
        window.finished.connect(lambda *_: self._forget_xy_plot(window))
        self.xy_plots.append(window)
        self._remember_xy_plots()
        if self._xy_timer is None:
            self._xy_timer = QtCore.QTimer(
                self, interval=XY_REFRESH_MS, timeout=self._refresh_xy_plots
            )
        self._xy_timer.start()
        window.show()
        self._refresh_xy_plots()
        return window

    def _forget_xy_plot(self, window) -> None:
        self.xy_plots = [w for w in self.xy_plots if w is not window]
        self._remember_xy_plots()
        if not self.xy_plots and self._xy_timer is not None:
            self._xy_timer.stop()  # nothing to draw: no timer

    def _remember_xy_plots(self) -> None:
        self.session.settings.xy_plots = [
            {"x": w.x_column, "y": w.y_column, "equal": w.equal, "whole": w.whole}
            for w in self.xy_plots
        ]

    def open_remembered_xy_plots(self, entries) -> None:
        """The XY plots of the settings or a setup (those of channels unknown here are left out)."""
        for entry in list(entries):
            try:
                self.open_xy_plot(entry["x"], entry["y"], entry["equal"], entry.get("whole", False))
            except ValueError:
                continue
        self._remember_xy_plots()

    @staticmethod
    def _xy_marker_points(
        window, column, time_s, rows: slice, markers
    ) -> list[tuple[float, float, str]]:
        """(x, y, label) of ``markers`` whose sample (the first at or after each one's time, of
        ``time_s``) is among ``rows``."""
        x, y = column(window.x_column), column(window.y_column)
        at = np.searchsorted(time_s, [m.time_s for m in markers])
        return [
            (float(x[i]), float(y[i]), marker.label)
            for marker, i in zip(markers, at)
            if rows.start <= i < rows.stop
        ]

    def close_xy_plots(self) -> None:
        for window in list(self.xy_plots):
            window.close()

    def _refresh_xy_plots(self) -> None:
        """Each XY window draws the stretch the time plots show (see the module docstring)."""
        if not self.xy_plots:
            return
        session = self.session
        if session.mode == "replay" and session.loaded is not None:
            time_s = session.loaded.block.time_s
            start_s, stop_s = self.plots.x_window()
            shown = slice(
                int(np.searchsorted(time_s, start_s, "left")),
                int(np.searchsorted(time_s, stop_s, "right")),
            )
            current = session.clock.index()
            column = session.replay_columns.__getitem__
            shown_text = f"{max(start_s, time_s[0]):.1f}–{min(stop_s, time_s[-1]):.1f} s as the plots show it; the dot: the cursor"
            for window in self.xy_plots:
                rows = slice(0, len(time_s)) if window.whole else shown
                text = "the whole log; the dot: the cursor" if window.whole else shown_text
                if rows.stop > rows.start:
                    window.show_samples(
                        ("replay", id(session.replay_columns), rows.start, rows.stop),
                        column,
                        rows,
                        current,
                        text,
                    )
                    window.show_markers(
                        self._xy_marker_points(window, column, time_s, rows, self._markers_shown())
                    )
        elif session.mode == "live" and session.plot_buffer.count:
            buffer, window_s = session.plot_buffer, session.settings.plot_window_s
            time_s = buffer.time()
            newest = float(time_s[-1])
            rows = slice(int(np.searchsorted(time_s, newest - window_s, "left")), len(time_s))
            text = f"the newest {window_s:g} s; the dot: the newest sample"
            if rows.stop <= rows.start:
                return
            for (
                window
            ) in self.xy_plots:  # live, "whole log" has no meaning: the plot window's seconds
                window.show_samples(
                    ("live", newest, rows.start, buffer.count),
                    buffer.column,
                    rows,
                    len(time_s) - 1,
                    text,
                )
                window.show_markers(
                    self._xy_marker_points(
                        window, buffer.column, time_s, rows, self._markers_shown()
                    )
                )
