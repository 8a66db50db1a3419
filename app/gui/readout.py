"""Each plot's value readout: the numbers behind the curves at the time cursor (replay) or at the
newest sample (live), in the channels' colours, in the plot's top-left corner.

Digits follow the plot's y span (about four significant digits of the range shown), so a value
never claims more precision than the plot can show and the text does not grow while the data
moves. A channel without a value there (a compass dropout, a silence) reads "–".
"""

from __future__ import annotations

import math

import pyqtgraph as pg
from pyqtgraph.Qt import QtGui, QtWidgets

from imuscope.core.session.plot_table import PlotSpec

NO_VALUE = "–"
RANGE_DIGITS = 3  # decimals of a span of 1–10 units; one fewer per decade above, one more below
MAX_DECIMALS = 6
READOUT_BACKGROUND = QtGui.QColor(
    24, 26, 30, 200
)  # the panel's colour, so text over curves stays legible
FLAGS_NONE = "no flag set"


def decimals_for_span(span: float) -> int:
    """Decimals that give about four significant digits of a plot ``span`` units tall."""
    if not span > 0 or not math.isfinite(span):
        return RANGE_DIGITS
    return min(max(RANGE_DIGITS - math.floor(math.log10(span)), 0), MAX_DECIMALS)


def value_text(value: float, decimals: int) -> str:
    """``value`` with ``decimals`` decimals; NaN or ±inf → "–"; no "-0.000"."""
    if not math.isfinite(value):
        return NO_VALUE
    text = f"{value:.{decimals}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def readout_html(spec: PlotSpec, value_of, span: float) -> str:
    """The readout of one plot: ``value_of(column) -> float`` gives each channel's value (NaN:
    none). Dashed channels (raw compass, thresholds) are left out, as in the title's legend.
    A flag-lane plot names the flags that are set instead."""
    if spec.lanes:
        states = [(channel, value_of(channel.column)) for channel in spec.channels]
        if all(not math.isfinite(state) for _, state in states):
            return NO_VALUE
        shown = [
            f"<span style='color:{channel.colour}'>{channel.label}</span>"
            for channel, state in states
            if math.isfinite(state) and state > 0.5
        ]
        return " · ".join(shown) or f"<span style='color:#9aa0a6'>{FLAGS_NONE}</span>"
    decimals = decimals_for_span(span)
    cells = []
    for channel in spec.channels:
        if channel.dashed:
            continue
        value = float(value_of(channel.column))
        clipped = spec.ceiling is not None and value >= spec.ceiling
        text = f"≥ {value_text(spec.ceiling, decimals)}" if clipped else value_text(value, decimals)
        cells.append(f"<span style='color:{channel.colour}'>{channel.label}</span> {text}")
    return " &nbsp;".join(cells)


class ValueReadout(QtWidgets.QGraphicsTextItem):
    """A small text pinned to a plot's top-left corner, on a translucent background.

    A plain text item rather than pyqtgraph's LabelItem: a LabelItem is a layout widget, and each
    new text asked its parent for a new geometry (measured: 2.4× the cost of an update)."""

    def __init__(self, viewbox: pg.ViewBox):
        super().__init__()
        self.setParentItem(viewbox)  # the view box itself is not scaled: pixels from its corner
        self.setPos(4, 2)
        self.setDefaultTextColor(QtGui.QColor("#e6e6e6"))
        font = self.font()
        font.setPointSize(8)
        self.setFont(font)
        self.setZValue(10)  # above the curves and the cursor
        # the curves beneath repaint every few frames; the text is a pixmap until it changes
        self.setCacheMode(QtWidgets.QGraphicsItem.CacheMode.DeviceCoordinateCache)
        self.html = ""

    def show_html(self, html: str) -> None:
        if html != self.html:  # re-laying out rich text is the cost; skip when unchanged
            self.html = html
            self.setHtml(html)

    def paint(self, painter, option, widget=None) -> None:
        if self.html:
            painter.fillRect(self.boundingRect(), READOUT_BACKGROUND)
            super().paint(painter, option, widget)
