"""The plot panel: draws whatever :data:`imuscope.core.session.plot_table.PLOTS` describes.

Drawing costs, not data, limit a live plot on software rendering, so the panel draws little:

- every curve gets at most two points (min, max) per pixel column (:func:`peak_decimate`),
  from the fixed-size rolling buffers live and from the visible part of the log in replay;
- live, the x axis is time relative to the newest sample (−window … 0 s), so the axes, ticks
  and grid never change while the data scrolls, and Qt repaints them from a cached pixmap;
- live, a few plots are redrawn per frame in turn (:meth:`PlotPanel.update_live`), so each
  frame repaints only part of the panel; y ranges follow the data a few times a second.

Drawn across every plot at once (:mod:`imuscope.app.gui.plot_overlays`): one time cursor, shared with the
3D view in replay (dragging it emits :attr:`PlotPanel.cursor_dragged`), the selected time range
and the recording's markers. Each plot's corner reads out its channels' values
(:meth:`PlotPanel.show_values`, :mod:`imuscope.app.gui.readout`).
"""

from __future__ import annotations

import time

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.core.session.buffers import RollingColumns, peak_decimate
from imuscope.app.gui.plot_overlays import PlotOverlays
from imuscope.core.session.plot_table import PLOTS, PlotSpec
from imuscope.app.gui.readout import ValueReadout, readout_html

LANE_HEIGHT = 1.0
LANE_FILL = 0.7  # a set flag fills this share of its lane
LANE_PLOT_HEIGHT_PX = 170  # tall enough for all five lane labels
LEFT_AXIS_PX = 44
LANE_AXIS_PX = 125  # a lane label wider than the axis would be dropped by pyqtgraph
REPLAY_MARGIN = 0.25  # replay decimates this share of the view width beyond each edge (panning)
LIVE_AXIS_LABEL = "time relative to the newest sample"
REPLAY_AXIS_LABEL = "time"

_CACHED = QtWidgets.QGraphicsItem.CacheMode.DeviceCoordinateCache


TITLE_CHARS = (
    60  # a longer title would widen its plot, and the panel with it: the rest of the legend is "…"
)


def _title_html(spec: PlotSpec) -> str:
    """Title with the unit and each channel's name in its colour (a legend that never overlaps)."""
    unit = f" ({spec.unit})" if spec.unit else ""
    seen, names = set(), []
    length = len(spec.title) + len(unit) + 2
    for channel in spec.channels:
        if channel.dashed or channel.label in seen or spec.lanes:
            continue
        seen.add(channel.label)
        length += len(channel.label) + 1
        if length > TITLE_CHARS:
            names.append("…")
            break
        names.append(f"<span style='color:{channel.colour}'>{channel.label}</span>")
    return f"<span style='font-size:9pt'><b>{spec.title}</b>{unit} &nbsp; {' '.join(names)}</span>"


class ChannelCurves(pg.GraphicsObject):
    """Every curve of one plot in one item: one paint call and a bounding box known in advance.

    pyqtgraph's PlotCurveItem recomputes its data bounds and pixel sizes (NaN-aware reductions,
    in Python) each time the scene asks for its bounding rect — several times per curve per
    frame, which cost more than drawing. Here the panel hands over already-decimated points
    and the box they span.
    """

    def __init__(self, pens: list):
        super().__init__()
        self.pens = list(pens)
        self.paths = [QtGui.QPainterPath() for _ in self.pens]
        self.x = np.zeros(0)
        self.columns: list[np.ndarray] = [np.zeros(0) for _ in self.pens]
        self._bounds = QtCore.QRectF()

    def set_curves(
        self, x: np.ndarray, columns: list[np.ndarray], pad_x: float, pad_y: float
    ) -> None:
        """Points in data coordinates: x (M,), one (M,) array per channel (NaN: a gap)."""
        self.x, self.columns = x, columns
        lows = [
            float(np.fmin.reduce(y)) if len(y) else np.nan for y in columns
        ]  # fmin/fmax: NaN only if all NaN
        highs = [float(np.fmax.reduce(y)) if len(y) else np.nan for y in columns]
        # a channel with no value in view (the reference, live) costs no path
        self.paths = [
            pg.arrayToQPath(x, y, connect="finite") if np.isfinite(low) else QtGui.QPainterPath()
            for y, low in zip(columns, lows)
        ]
        bounds = QtCore.QRectF()
        if len(x):
            low = min((v for v in lows if np.isfinite(v)), default=np.nan)
            high = max((v for v in highs if np.isfinite(v)), default=np.nan)
            if np.isfinite(low) and np.isfinite(high):
                # Padded so a flat line still has an area (and its pen width is inside).
                bounds = QtCore.QRectF(
                    float(x[0]) - pad_x,
                    low - pad_y,
                    float(x[-1] - x[0]) + 2 * pad_x,
                    high - low + 2 * pad_y,
                )
        if bounds != self._bounds:
            self.prepareGeometryChange()
            self._bounds = bounds
        self.update()

    def boundingRect(self) -> QtCore.QRectF:
        return self._bounds

    def paint(self, painter, *args) -> None:
        # The view does not save painter state between items (DontSavePainterState): without
        # this, a brush left by an item painted before (the selected range) fills the curves.
        painter.setBrush(QtCore.Qt.BrushStyle.NoBrush)
        for pen, path in zip(self.pens, self.paths):
            painter.setPen(pen)
            painter.drawPath(path)


class PlotPanel(PlotOverlays, pg.GraphicsLayoutWidget):
    """Stacked plots with one time range and a shared draggable time cursor."""

    cursor_dragged = QtCore.Signal(float)  # seconds, when the user drags the cursor
    range_dragged = QtCore.Signal(
        float, float
    )  # seconds (start, stop), when the user drags the range

    def __init__(self, specs: tuple[PlotSpec, ...] = PLOTS, parent=None):
        super().__init__(parent)
        self.setBackground((24, 26, 30))
        # Items repaint only where they changed; no antialiasing adjustment of dirty rects.
        self.setOptimizationFlag(
            QtWidgets.QGraphicsView.OptimizationFlag.DontAdjustForAntialiasing, True
        )
        self.setOptimizationFlag(
            QtWidgets.QGraphicsView.OptimizationFlag.DontSavePainterState, True
        )
        # Curves change shape every frame: keeping a BSP index of item positions up to date costs
        # more than the linear search over a few dozen items it would save.
        self.scene().setItemIndexMethod(QtWidgets.QGraphicsScene.ItemIndexMethod.NoIndex)
        self.specs = tuple(specs)
        self.plots: dict[str, pg.PlotItem] = {}
        self.items: dict[str, ChannelCurves] = {}  # plot key → its curves
        self.columns: dict[str, list[str]] = {}  # plot key → display-frame column per channel
        self._init_overlays()
        self.readouts: dict[str, ValueReadout] = {}  # plot key → its value readout
        self.values_visible = True
        self._readout_at: dict[str, float] = {}  # plot key → time.monotonic() of its last readout
        self.live = False
        self._linking = False
        self._live_turn = 0
        self._replay_time: np.ndarray | None = None
        self._replay_column = None
        self._refresh_timer = QtCore.QTimer(self, singleShot=True, interval=0)
        self._refresh_timer.timeout.connect(self._refresh_replay)
        self._axis_label = REPLAY_AXIS_LABEL
        self._bottom_keys: set[str] = set()
        for spec in specs:
            plot = pg.PlotItem()
            self._setup_plot(plot, spec)
            if spec.lanes:
                plot.setFixedHeight(LANE_PLOT_HEIGHT_PX)
        self.ci.layout.setSpacing(2)
        self.shown_keys: list[str] = []  # on screen now
        self.wanted_keys: list[
            str
        ] = []  # the user's choice (a truth plot waits for a log with truth)
        self.truth_available = False
        self.show_plots([spec.key for spec in specs])

    def show_plots(self, keys) -> None:
        """Show only the plots ``keys`` (at least one; in table order), laid out again so they
        share the room: two columns (an odd last plot takes the whole row), flag lanes full width
        at the bottom. A hidden plot costs nothing: it is out of the scene and never redrawn.
        Plots that need a ground truth appear only while :attr:`truth_available`."""
        self.wanted_keys = [spec.key for spec in self.specs if spec.key in set(keys)]
        self._lay_out()

    def add_plot(self, spec: PlotSpec, shown: bool = True) -> None:
        """Add a plot after the others (a plot of one's own), shown unless ``shown`` is False;
        a plot with the same key is replaced."""
        if spec.key in self.plots:
            self.remove_plot(spec.key)
        window = self.x_window() if self.shown_keys else None
        self.specs = (*self.specs, spec)
        plot = pg.PlotItem()
        self._linking = True  # its default x range must not reach the others
        try:
            self._setup_plot(plot, spec)
            if window is not None:
                plot.setXRange(*window, padding=0)
        finally:
            self._linking = False
        self._match_overlays(plot)
        if self.live:
            plot.setMouseEnabled(x=False)
        self.wanted_keys = [
            s.key
            for s in self.specs
            if s.key in set(self.wanted_keys) or shown and s.key == spec.key
        ]
        self._lay_out()
        self._fit_to_view()

    def remove_plot(self, key: str) -> None:
        """Take the plot ``key`` off the panel for good."""
        if key not in self.plots:
            return
        if key in self.shown_keys:
            self.ci.removeItem(self.plots[key])
            self.shown_keys.remove(key)
        self.specs = tuple(spec for spec in self.specs if spec.key != key)
        self._forget_overlays(key, self.plots[key])
        for table in (self.plots, self.items, self.columns, self.readouts, self._readout_at):
            table.pop(key, None)
        self.wanted_keys = [k for k in self.wanted_keys if k != key]
        self._lay_out()
        self._fit_to_view()

    def _fit_to_view(self) -> None:
        """The layout back to the view's size: a plot added or removed can leave it at its own
        preferred width, wider than the dock (measured: 838 px in an 820 px dock)."""
        self.setRange(
            QtCore.QRectF(0, 0, self.width(), self.height()), padding=0, disableAutoPixel=False
        )

    def set_truth_available(self, available: bool) -> None:
        if bool(available) != self.truth_available:
            self.truth_available = bool(available)
            self._lay_out()

    def _lay_out(self) -> None:
        wanted = set(self.wanted_keys)
        possible = [spec for spec in self.specs if self.truth_available or not spec.needs_truth]
        shown = [spec for spec in possible if spec.key in wanted] or possible[:1]
        for key in self.shown_keys:
            self.ci.removeItem(self.plots[key])
        normal = [spec for spec in shown if not spec.lanes]
        lanes = [spec for spec in shown if spec.lanes]
        for index, spec in enumerate(normal):
            row, col = divmod(index, 2)
            alone = index == len(normal) - 1 and col == 0  # an odd last plot takes the whole row
            self.ci.addItem(self.plots[spec.key], row=row, col=col, colspan=2 if alone else 1)
            # full width, its time axis lines up with the flag lanes' below it
            self.plots[spec.key].getAxis("left").setWidth(
                LANE_AXIS_PX if alone and lanes else LEFT_AXIS_PX
            )
        for offset, spec in enumerate(lanes):
            self.ci.addItem(
                self.plots[spec.key], row=(len(normal) + 1) // 2 + offset, col=0, colspan=2
            )
        self.shown_keys = [spec.key for spec in shown]
        # One time axis, at the bottom: fewer axes to draw. Without lanes, the last row's plots.
        last_row = normal[-2:] if len(normal) % 2 == 0 else normal[-1:]
        self._bottom_keys = {spec.key for spec in lanes} or {spec.key for spec in last_row}
        for key, plot in self.plots.items():
            plot.showAxis("bottom", key in self._bottom_keys)
        self._set_axis_label(self._axis_label)
        self._live_turn = 0
        if not self.live and self._replay_time is not None:
            self._refresh_timer.start()  # a plot shown again gets the log's curves

    def _setup_plot(self, plot: pg.PlotItem, spec: PlotSpec) -> None:
        plot.setTitle(_title_html(spec))
        plot.titleLabel.item.setCacheMode(_CACHED)
        plot.showGrid(x=True, y=True, alpha=0.15)
        plot.setMenuEnabled(True)
        plot.hideButtons()
        for name in ("left", "bottom"):
            plot.getAxis(name).setCacheMode(
                _CACHED
            )  # axes and grid: a pixmap until the range moves
        plot.getAxis("left").setWidth(LEFT_AXIS_PX)
        # X ranges are linked by value (see _on_x_range_changed), not with setXLink: pyqtgraph
        # links by screen position, which shifts the full-width flags plot against the others.
        plot.getViewBox().sigXRangeChanged.connect(self._on_x_range_changed)
        pens = [
            pg.mkPen(
                channel.colour,
                width=1,
                style=QtCore.Qt.PenStyle.DashLine
                if channel.dashed
                else QtCore.Qt.PenStyle.SolidLine,
            )
            for channel in spec.channels
        ]
        item = ChannelCurves(pens)
        plot.addItem(item)
        self.items[spec.key] = item
        if spec.lanes:
            axis = plot.getAxis("left")
            axis.setTicks(
                [
                    [
                        (lane * LANE_HEIGHT + LANE_FILL / 2, ch.label)
                        for lane, ch in enumerate(spec.channels)
                    ]
                ]
            )
            axis.setStyle(textFillLimits=[(0, 1.0)])  # never drop a lane's label for lack of room
            axis.setWidth(LANE_AXIS_PX)
            plot.setYRange(-0.1, len(spec.channels) * LANE_HEIGHT, padding=0)
            plot.setMouseEnabled(y=False)
        # Ranges are set by this panel (fit_y_ranges a few times a second, x by the mode), not by
        # pyqtgraph's per-frame auto-range: a changing range redraws the axis, the costliest item.
        plot.enableAutoRange(x=False, y=False)
        self._add_overlays(plot)
        self.plots[spec.key] = plot
        self.columns[spec.key] = [channel.column for channel in spec.channels]
        self.readouts[spec.key] = ValueReadout(plot.getViewBox())

    def _set_axis_label(self, text: str) -> None:
        self._axis_label = text
        for key in self._bottom_keys:
            axis = self.plots[key].getAxis("bottom")
            # Seconds, always: no "ms"/"ks" rescaling of the ticks (pyqtgraph 0.14 freezes the
            # scale of the moment when auto-SI is merely disabled, so allow it nowhere).
            axis.setLabel(f"{text} (s)", siPrefixEnableRanges=())
            axis.enableAutoSIPrefix(False)

    # --- ranges ----------------------------------------------------------------------------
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
        if not self.live and self._replay_time is not None:
            self._refresh_timer.start()  # once per event-loop pass, however many plots moved

    def set_x_window(self, start_s: float, stop_s: float) -> None:
        self.plots[self.shown_keys[0]].setXRange(start_s, stop_s, padding=0)

    def x_window(self) -> tuple[float, float]:
        return tuple(self.plots[self.shown_keys[0]].viewRange()[0])

    def shown_specs(self) -> list[PlotSpec]:
        shown = set(self.shown_keys)
        return [spec for spec in self.specs if spec.key in shown]

    def fit_y_ranges(self, time_s: np.ndarray, column, start_s: float, stop_s: float) -> None:
        """Fit each plot's y range to its data between start_s and stop_s (with hysteresis:
        grow at once, shrink only when the data uses less than 40 % of the range)."""
        lo = int(np.searchsorted(time_s, start_s, side="left"))
        hi = int(np.searchsorted(time_s, stop_s, side="right"))
        if hi - lo < 1:
            return
        for spec in self.shown_specs():
            if spec.lanes:
                continue
            low, high = np.inf, -np.inf
            for name in self.columns[spec.key]:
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

    def _bin_s(self, plot: pg.PlotItem, width_s: float) -> float:
        """Seconds per pixel column of ``plot`` for a view ``width_s`` wide."""
        pixels = max(plot.getViewBox().width(), 50.0)
        return width_s / pixels

    def _set_curves(self, spec: PlotSpec, x: np.ndarray, columns: list[np.ndarray]) -> None:
        if spec.lanes:
            # a NaN (a silence in the stream) stays NaN: a break in the lane, not a dip to "off"
            columns = [
                lane * LANE_HEIGHT + LANE_FILL * values for lane, values in enumerate(columns)
            ]
        (x0, x1), (y0, y1) = self.plots[spec.key].viewRange()
        self.items[spec.key].set_curves(
            np.asarray(x, dtype=float), columns, 0.01 * (x1 - x0), 0.01 * (y1 - y0)
        )

    # --- live ------------------------------------------------------------------------------
    def begin_live(self, window_s: float) -> None:
        """Live mode: x is time relative to the newest sample, from −window_s to 0."""
        self.live = True
        self._replay_time = self._replay_column = None
        self.show_cursor(False)
        self.clear_range()
        self.set_markers([], [])
        self.set_truth_available(False)  # the live stream carries no truth
        self.clear_data()
        self._set_axis_label(LIVE_AXIS_LABEL)
        for plot in self.plots.values():
            plot.setMouseEnabled(x=False)
        self.set_live_window(window_s)

    def set_live_window(self, window_s: float) -> None:
        self._live_window_s = float(window_s)
        self.set_x_window(-self._live_window_s, 0.0)

    def update_live(self, buffer: RollingColumns, plots_per_call: int | None = None) -> list[str]:
        """Redraw the next ``plots_per_call`` plots (all when None) from ``buffer``, in turn.

        Returns the keys of the plots redrawn."""
        time_s = buffer.time()
        if time_s.shape[0] < 2:
            return []
        newest = float(time_s[-1])
        keys = self.shown_keys
        count = len(keys) if plots_per_call is None else min(plots_per_call, len(keys))
        chosen = [keys[(self._live_turn + i) % len(keys)] for i in range(count)]
        self._live_turn = (self._live_turn + count) % len(keys)
        specs = {spec.key: spec for spec in self.specs}
        for key in chosen:
            spec = specs[key]
            bin_s = self._bin_s(self.plots[key], self._live_window_s)
            columns = [buffer.column(name) for name in self.columns[key]]
            x, columns = peak_decimate(time_s, columns, bin_s)
            self._set_curves(spec, x - newest, columns)
        return chosen

    # --- replay ----------------------------------------------------------------------------
    def set_data(self, time_s: np.ndarray, column) -> None:
        """Replay: show a whole log; ``column(name)`` returns the (N,) values of a display-frame
        column. Only the visible part is drawn, decimated to the plot's pixels."""
        if self.live:
            self.live = False
            self._set_axis_label(REPLAY_AXIS_LABEL)
            for plot in self.plots.values():
                plot.setMouseEnabled(x=True)
        self._replay_time = np.asarray(time_s, dtype=float)
        self._replay_column = column
        self._refresh_replay()

    def _refresh_replay(self) -> None:
        time_s = self._replay_time
        if time_s is None or self._replay_column is None or not len(time_s):
            return
        start, stop = self.x_window()
        width = max(stop - start, 1e-6)
        lo = int(np.searchsorted(time_s, start - REPLAY_MARGIN * width, side="left"))
        hi = int(np.searchsorted(time_s, stop + REPLAY_MARGIN * width, side="right"))
        lo, hi = max(lo - 1, 0), min(hi + 1, len(time_s))
        for spec in self.shown_specs():
            bin_s = self._bin_s(self.plots[spec.key], width)
            columns = [
                np.asarray(self._replay_column(name))[lo:hi] for name in self.columns[spec.key]
            ]
            x, columns = peak_decimate(time_s[lo:hi], columns, bin_s)
            self._set_curves(spec, x, columns)

    def clear_data(self) -> None:
        # Not named clear(): GraphicsLayoutWidget binds clear() to its layout on the instance.
        self._replay_time = self._replay_column = None
        self.clear_values()
        for key, item in self.items.items():
            if len(item.x):
                item.set_curves(np.zeros(0), [np.zeros(0)] * len(self.columns[key]), 0.0, 0.0)

    # --- value readouts --------------------------------------------------------------------
    def show_values(self, value_of, keys=None, every_s: float = 0.0) -> None:
        """The plots' readouts from ``value_of(column) -> float`` (NaN: no value there), e.g.
        the samples at the cursor; digits follow each plot's current y span. ``keys``: only these
        plots (default: all); ``every_s``: leave a readout that changed less than this long ago.

        Live, pass the plots just redrawn: a readout changing on a plot that is not being
        redrawn anyway would repaint the curves beneath it (measured: +5 % of a core)."""
        if not self.values_visible:
            return
        now = time.monotonic()
        specs = {spec.key: spec for spec in self.specs}
        for key in self.shown_keys if keys is None else keys:
            if every_s and now - self._readout_at.get(key, -np.inf) < every_s:
                continue
            self._readout_at[key] = now
            low, high = self.plots[key].viewRange()[1]
            self.readouts[key].show_html(readout_html(specs[key], value_of, high - low))

    def set_values_visible(self, visible: bool) -> None:
        self.values_visible = bool(visible)
        for readout in self.readouts.values():
            readout.setVisible(self.values_visible)

    def clear_values(self) -> None:
        for readout in self.readouts.values():
            readout.show_html("")
