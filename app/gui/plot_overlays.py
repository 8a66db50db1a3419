"""What the plot panel draws across every plot at once: the time cursor, the selected time range
and the recording's markers (a mixin of :class:`imuscope.app.gui.plots.PlotPanel`, which holds the signals
``cursor_dragged`` and ``range_dragged``: Qt signals belong to the QObject class itself).

One item per plot for each, all moved together; ``_syncing`` keeps the items' own change signals
from echoing while the panel moves them.
"""

from __future__ import annotations

import pyqtgraph as pg
from pyqtgraph.Qt import QtCore

CURSOR_COLOUR = "#ffd166"
MARKER_COLOUR = "#f4a261"  # markers set while recording
LABEL_HEIGHTS = (0.1, 0.24, 0.38)  # of a marker's label, from the bottom of the plot, in turn
MAX_MARKERS_SHOWN = 200  # more lines than this would cost more to draw than they tell
RANGE_COLOUR = "#8ecae6"  # the selected time range (the cursor is amber)


class PlotOverlays:
    """Cursor, range and markers of the plot panel (mixin)."""

    def _init_overlays(self) -> None:
        self.cursors: list[pg.InfiniteLine] = []  # one per plot
        self.regions: list[pg.LinearRegionItem] = []  # the selected time range, one per plot
        self._selected_range: tuple[float, float] | None = None
        self._marker_lines: list[
            tuple[str, pg.InfiniteLine, float]
        ] = []  # (plot key, line, time s)
        self._cursor_time_s = 0.0
        self._syncing = False
        self._overlay_of: dict = {}  # plot → (its cursor, its range item)
        self._marker_args: tuple = (
            (),
            (),
            0.0,
        )  # the last set_markers call, for a plot added later

    def _add_overlays(self, plot: pg.PlotItem) -> None:
        """The cursor and the range items of one plot (hidden until used)."""
        cursor = pg.InfiniteLine(
            angle=90,
            movable=True,
            pen=pg.mkPen(CURSOR_COLOUR, width=1.5),
            hoverPen=pg.mkPen("#ffffff", width=2),
        )
        cursor.setVisible(False)
        cursor.sigPositionChanged.connect(self._on_cursor_moved)
        plot.addItem(cursor, ignoreBounds=True)
        self.cursors.append(cursor)
        region = pg.LinearRegionItem(
            brush=pg.mkBrush(RANGE_COLOUR + "30"),
            hoverBrush=pg.mkBrush(RANGE_COLOUR + "50"),
            pen=pg.mkPen(RANGE_COLOUR, width=1),
            hoverPen=pg.mkPen("#ffffff", width=2),
        )
        region.setZValue(-5)  # under the curves; its edges and body still take the mouse
        region.setVisible(False)
        region.sigRegionChanged.connect(self._on_region_moved)
        plot.addItem(region, ignoreBounds=True)
        self.regions.append(region)
        self._overlay_of[plot] = (cursor, region)

    def _match_overlays(self, plot: pg.PlotItem) -> None:
        """A plot added later shows the cursor, range and markers the others show."""
        cursor, region = self._overlay_of[plot]
        self._syncing = True
        try:
            cursor.setVisible(any(c.isVisible() for c in self.cursors if c is not cursor))
            cursor.setValue(self._cursor_time_s)
            if self._selected_range is not None:
                region.setRegion(self._selected_range)
                region.setVisible(True)
        finally:
            self._syncing = False
        self.set_markers(*self._marker_args)

    def _forget_overlays(self, key: str, plot: pg.PlotItem) -> None:
        """The overlays of a plot taken off the panel."""
        cursor, region = self._overlay_of.pop(plot)
        self.cursors.remove(cursor)
        self.regions.remove(region)
        self._marker_lines = [entry for entry in self._marker_lines if entry[0] != key]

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

    # --- markers --------------------------------------------------------------------------
    def set_markers(self, times_s, labels, offset_s: float = 0.0) -> None:
        """Dashed lines at ``times_s`` (drawn at time − ``offset_s``: live, the newest sample's
        time) with their ``labels`` in every plot; none: removed. At most MAX_MARKERS_SHOWN."""
        self._marker_args = (list(times_s), list(labels), offset_s)
        for key, line, _ in self._marker_lines:
            self.plots[key].removeItem(line)
        self._marker_lines = []
        pen = pg.mkPen(MARKER_COLOUR, width=1, style=QtCore.Qt.PenStyle.DashLine)
        for key, plot in self.plots.items():
            for k, (time_s, label) in enumerate(list(zip(times_s, labels))[-MAX_MARKERS_SHOWN:]):
                # the label in the lower half (the value readout holds the top-left corner), at one
                # of three heights in turn, so that the notes of neighbouring markers do not run together
                line = pg.InfiniteLine(
                    pos=float(time_s) - offset_s,
                    angle=90,
                    movable=False,
                    pen=pen,
                    label=str(label),
                    labelOpts={
                        "position": LABEL_HEIGHTS[k % len(LABEL_HEIGHTS)],
                        "color": MARKER_COLOUR,
                        "anchors": [(0, 0.5), (0, 0.5)],
                    },
                )
                plot.addItem(line, ignoreBounds=True)
                self._marker_lines.append((key, line, float(time_s)))

    def shift_markers(self, offset_s: float, keys) -> None:
        """Live: move the markers of the plots ``keys`` (those being redrawn anyway) to time −
        ``offset_s``, so they scroll with the data."""
        keys = set(keys)
        for key, line, time_s in self._marker_lines:
            if key in keys:
                line.setValue(time_s - offset_s)

    # --- the selected time range -----------------------------------------------------------
    @property
    def selected_range(self) -> tuple[float, float] | None:
        """(start_s, stop_s) of the range shown in every plot, or None."""
        return self._selected_range

    def set_range(self, start_s: float, stop_s: float) -> None:
        """Show the range ``start_s``–``stop_s`` in every plot (no signal: the caller knows)."""
        self._selected_range = tuple(sorted((float(start_s), float(stop_s))))
        self._syncing = True
        try:
            for region in self.regions:
                region.setRegion(self._selected_range)
                region.setVisible(True)
        finally:
            self._syncing = False

    def clear_range(self) -> None:
        self._selected_range = None
        for region in self.regions:
            region.setVisible(False)

    def _on_region_moved(self, region: pg.LinearRegionItem) -> None:
        if self._syncing:
            return
        self.set_range(*region.getRegion())
        self.range_dragged.emit(*self._selected_range)

    def _on_cursor_moved(self, line: pg.InfiniteLine) -> None:
        if self._syncing:
            return
        self.set_cursor(line.value())
        self.cursor_dragged.emit(self._cursor_time_s)
