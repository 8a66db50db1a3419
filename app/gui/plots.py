"""The plot panel: draws whatever :data:`app.gui.plot_table.PLOTS` describes.

Live, the curves show views of fixed-size rolling buffers (one ``setData`` per curve per frame,
never per sample); in replay they hold the whole log and pyqtgraph's downsampling and
clip-to-view keep redraws cheap. One time cursor (an InfiniteLine per plot, all moving together)
is shared with the 3D view: dragging it emits :attr:`PlotPanel.cursor_dragged`.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore

from app.gui.plot_table import PLOTS, PlotSpec

LANE_HEIGHT = 1.0
LANE_FILL = 0.7  # a set flag fills this share of its lane


def _title_html(spec: PlotSpec) -> str:
    """Title with the unit and each channel's name in its colour (a legend that never overlaps)."""
    unit = f" ({spec.unit})" if spec.unit else ""
    seen, names = set(), []
    for channel in spec.channels:
        if channel.dashed or channel.label in seen:
            continue
        seen.add(channel.label)
        names.append(f"<span style='color:{channel.colour}'>{channel.label}</span>")
    return f"<span style='font-size:9pt'><b>{spec.title}</b>{unit} &nbsp; {' '.join(names)}</span>"


class PlotPanel(pg.GraphicsLayoutWidget):
    """Stacked, x-linked plots with a shared draggable time cursor."""

    cursor_dragged = QtCore.Signal(float)  # seconds, when the user drags the cursor

    def __init__(self, specs: tuple[PlotSpec, ...] = PLOTS, parent=None):
        super().__init__(parent)
        self.setBackground((24, 26, 30))
        self.specs = specs
        self.plots: dict[str, pg.PlotItem] = {}
        self.curves: dict[str, list[tuple[str, pg.PlotDataItem]]] = {}
        self.cursors: list[pg.InfiniteLine] = []
        self._cursor_time_s = 0.0
        self._syncing = False
        self._linking = False
        first = None
        normal = [spec for spec in specs if not spec.lanes]
        lanes = [spec for spec in specs if spec.lanes]
        for index, spec in enumerate(normal):
            row, col = divmod(index, 2)
            plot = self.addPlot(row=row, col=col)
            self._setup_plot(plot, spec, first)
            first = first or plot
        for offset, spec in enumerate(lanes):
            row = (len(normal) + 1) // 2 + offset
            plot = self.addPlot(row=row, col=0, colspan=2)
            self._setup_plot(plot, spec, first)
            first = first or plot
            plot.setMaximumHeight(150)
            plot.setMinimumHeight(120)
        self.ci.layout.setSpacing(2)
        # One time axis, at the bottom (the plots are x-linked): fewer axes to repaint per frame.
        bottom_keys = {spec.key for spec in lanes} or {normal[-1].key}
        for key, plot in self.plots.items():
            if key not in bottom_keys:
                plot.hideAxis("bottom")
            else:
                plot.setLabel("bottom", "time", units="s")

    def _setup_plot(self, plot: pg.PlotItem, spec: PlotSpec, link_to) -> None:
        plot.setTitle(_title_html(spec))
        plot.showGrid(x=True, y=True, alpha=0.15)
        plot.setDownsampling(auto=True, mode="peak")
        plot.setClipToView(True)
        plot.setMenuEnabled(True)
        plot.getAxis("left").setWidth(44)
        plot.hideButtons()
        # X ranges are linked by value (see _on_x_range_changed), not with setXLink: pyqtgraph
        # links by screen position, which shifts the full-width flags plot against the others.
        plot.getViewBox().sigXRangeChanged.connect(self._on_x_range_changed)
        curves = []
        for lane, channel in enumerate(spec.channels):
            pen = pg.mkPen(channel.colour, width=1,
                           style=QtCore.Qt.PenStyle.DashLine if channel.dashed else QtCore.Qt.PenStyle.SolidLine)
            curve = plot.plot(pen=pen, name=channel.label)
            curve.setSkipFiniteCheck(False)
            curves.append((channel.column, curve))
        if spec.lanes:
            axis = plot.getAxis("left")
            axis.setTicks([[(lane * LANE_HEIGHT + LANE_FILL / 2, ch.label) for lane, ch in enumerate(spec.channels)]])
            axis.setWidth(100)
            plot.setYRange(-0.1, len(spec.channels) * LANE_HEIGHT, padding=0)
            plot.setMouseEnabled(y=False)
            plot.enableAutoRange(y=False)
        else:
            # Y ranges are fitted by fit_y_ranges() a few times a second, not by pyqtgraph's
            # per-frame auto-range: a changing range repaints the axis, the costliest item here.
            plot.enableAutoRange(x=False, y=False)
        cursor = pg.InfiniteLine(angle=90, movable=True, pen=pg.mkPen("#ffd166", width=1.5),
                                 hoverPen=pg.mkPen("#ffffff", width=2))
        cursor.setVisible(False)
        cursor.sigPositionChanged.connect(self._on_cursor_moved)
        plot.addItem(cursor, ignoreBounds=True)
        self.cursors.append(cursor)
        self.plots[spec.key] = plot
        self.curves[spec.key] = curves

    # --- data ------------------------------------------------------------------------------
    def _on_x_range_changed(self, viewbox, x_range) -> None:
        if self._linking:
            return
        self._linking = True
        try:
            for plot in self.plots.values():
                if plot.getViewBox() is not viewbox:
                    plot.setXRange(*x_range, padding=0)
        finally:
            self._linking = False

    def _lane_values(self, spec: PlotSpec, lane: int, values: np.ndarray) -> np.ndarray:
        return lane * LANE_HEIGHT + LANE_FILL * np.nan_to_num(values, nan=0.0)

    def set_data(self, time_s: np.ndarray, column) -> None:
        """Set every curve: ``column(name)`` returns the (N,) values of a display-frame column."""
        for spec in self.specs:
            for lane, (name, curve) in enumerate(self.curves[spec.key]):
                values = column(name)
                if spec.lanes:
                    values = self._lane_values(spec, lane, values)
                curve.setData(time_s, values, connect="finite")

    def fit_y_ranges(self, time_s: np.ndarray, column, start_s: float, stop_s: float) -> None:
        """Fit each plot's y range to its data between start_s and stop_s (with hysteresis:
        grow at once, shrink only when the data uses less than 40 % of the range)."""
        lo = int(np.searchsorted(time_s, start_s, side="left"))
        hi = int(np.searchsorted(time_s, stop_s, side="right"))
        if hi - lo < 1:
            return
        for spec in self.specs:
            if spec.lanes:
                continue
            low, high = np.inf, -np.inf
            for name, _ in self.curves[spec.key]:
                values = column(name)[lo:hi]
                finite = values[np.isfinite(values)]
                if finite.size:
                    low, high = min(low, float(finite.min())), max(high, float(finite.max()))
            if not np.isfinite(low):
                continue
            span = max(high - low, 1e-6 if spec.unit == "" else 1e-3)
            plot = self.plots[spec.key]
            current_low, current_high = plot.viewRange()[1]
            current_span = current_high - current_low
            inside = current_low <= low and high <= current_high
            if inside and span >= 0.4 * current_span:
                continue
            pad = 0.08 * span
            plot.setYRange(low - pad, high + pad, padding=0)

    def set_x_window(self, start_s: float, stop_s: float) -> None:
        first = next(iter(self.plots.values()))
        first.setXRange(start_s, stop_s, padding=0)

    def x_window(self) -> tuple[float, float]:
        first = next(iter(self.plots.values()))
        return tuple(first.viewRange()[0])

    def clear_data(self) -> None:
        # Not named clear(): GraphicsLayoutWidget binds clear() to its layout on the instance.
        for curves in self.curves.values():
            for _, curve in curves:
                if curve.xData is not None and len(curve.xData):
                    curve.setData(np.zeros(0), np.zeros(0))

    # --- the shared cursor -----------------------------------------------------------------
    def show_cursor(self, visible: bool) -> None:
        for cursor in self.cursors:
            cursor.setVisible(visible)

    @property
    def cursor_time_s(self) -> float:
        return self._cursor_time_s

    def set_cursor(self, time_s: float) -> None:
        """Move every plot's cursor to ``time_s`` (no signal: the caller already knows)."""
        self._cursor_time_s = float(time_s)
        self._syncing = True
        try:
            for cursor in self.cursors:
                cursor.setValue(self._cursor_time_s)
        finally:
            self._syncing = False

    def keep_cursor_visible(self, margin_fraction: float = 0.75) -> None:
        """Scroll the x range (keeping its width) so the cursor is on screen."""
        start, stop = self.x_window()
        width = max(stop - start, 1e-3)
        t = self._cursor_time_s
        if t < start or t > stop:
            self.set_x_window(t - margin_fraction * width, t + (1 - margin_fraction) * width)

    def _on_cursor_moved(self, line: pg.InfiniteLine) -> None:
        if self._syncing:
            return
        self.set_cursor(line.value())
        self.cursor_dragged.emit(self._cursor_time_s)
