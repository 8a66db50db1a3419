"""The filter's position uncertainty drawn where the position is: the 3D view, the XY map, the
position plot.

An engine that estimates its position's standard deviation (the INS: the results' ``pos_sd_m``
diagnostic, the results file's ``pos_sd_e_m``, ``pos_sd_n_m``, ``pos_sd_u_m``) gets

- in the 3D view, at the board: the 2σ ellipse in the ground (E–N) plane, semi-axes 2σ_E along
  east and 2σ_N along north, and a vertical bar of ±2σ_U through the board;
- in an XY plot of pos N against pos E: the band swept by that ellipse along the path drawn, and
  the ellipse itself at the dot;
- in the position plot: each axis's ±2σ band around its curve.

The filter gives a standard deviation per axis (its covariance's diagonal), so the ellipse's
axes are east and north. Nothing is drawn for results without the columns (an attitude engine):
every item is hidden. Frames: the 3D points go through ``imuscope.core.frames.enu_to_gl`` only.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
import pyqtgraph.opengl as gl
from pyqtgraph.Qt import QtCore, QtGui

from imuscope.core.frames import enu_to_gl
from imuscope.core.session.plot_table import X_COLOUR, Y_COLOUR, Z_COLOUR

SIGMAS = 2.0  # the ellipse and the bands are ±2σ: the truth should lie inside ~95 % of the time
ELLIPSE_POINTS = 72
BAR_CAP_FRACTION = (
    0.15  # the vertical bar's end ticks, as a share of the ellipse's smaller semi-axis
)
MAX_BAND_POINTS = (
    600  # the XY band's polygon, and each position band, are thinned to this many points
)
ELLIPSE_COLOUR = "#f4d35e"
SD_COLUMNS = (
    "pos_sd_m_x",
    "pos_sd_m_y",
    "pos_sd_m_z",
)  # display-frame columns: σ east, north, up (m)


def position_sd(results) -> np.ndarray | None:
    """(n, 3) σ east, north, up (m) of ``results``, or None when the engine gave none."""
    sd = (getattr(results, "diagnostics", None) or {}).get("pos_sd_m")
    if sd is None:
        return None
    sd = np.asarray(sd, dtype=float)
    return sd if sd.ndim == 2 and sd.shape[1] == 3 and np.isfinite(sd).any() else None


def ellipse_enu(
    centre_enu,
    sd_east_m: float,
    sd_north_m: float,
    sigmas: float = SIGMAS,
    points: int = ELLIPSE_POINTS,
) -> np.ndarray:
    """(points + 1, 3) ENU points of the closed ``sigmas``-σ ellipse around ``centre_enu`` in its
    horizontal plane, semi-axes sigmas·σ_E along east and sigmas·σ_N along north."""
    angle = np.linspace(0.0, 2.0 * np.pi, points + 1)
    centre = np.asarray(centre_enu, dtype=float)
    return np.column_stack(
        [
            centre[0] + sigmas * sd_east_m * np.cos(angle),
            centre[1] + sigmas * sd_north_m * np.sin(angle),
            np.full(points + 1, centre[2]),
        ]
    )


def ellipse_and_bar_segments_enu(centre_enu, sd_enu_m, sigmas: float = SIGMAS) -> np.ndarray:
    """ENU vertices of line segments (consecutive pairs, for GL ``mode="lines"``): the ellipse,
    then the vertical bar ±sigmas·σ_U with a short tick at each end."""
    centre = np.asarray(centre_enu, dtype=float)
    sd_e, sd_n, sd_u = (float(v) for v in sd_enu_m)
    ring = ellipse_enu(centre, sd_e, sd_n, sigmas)
    segments = [np.repeat(ring, 2, axis=0)[1:-1]]
    half = sigmas * sd_u
    if np.isfinite(half) and half > 0:
        tick = BAR_CAP_FRACTION * sigmas * min(sd_e, sd_n)
        low, high = centre - [0, 0, half], centre + [0, 0, half]
        segments.append(
            np.array(
                [
                    low,
                    high,
                    low - [tick, 0, 0],
                    low + [tick, 0, 0],
                    high - [tick, 0, 0],
                    high + [tick, 0, 0],
                ]
            )
        )
    return np.vstack(segments)


class SceneUncertainty:
    """The 2σ ellipse and the vertical bar at the board, in a Scene3D (one GL item)."""

    def __init__(self, scene):
        self.item = gl.GLLinePlotItem(
            pos=np.zeros((2, 3)),
            mode="lines",
            width=1.5,
            antialias=False,
            color=_rgba(ELLIPSE_COLOUR, 0.9),
            glOptions="translucent",
        )
        self.item.setVisible(False)
        scene.addItem(self.item)
        self.sd_enu_m: np.ndarray | None = None  # what is drawn (None: hidden)

    def show(self, centre_enu, sd_enu_m) -> None:
        """Draw around ``centre_enu`` (m ENU) for σ ``sd_enu_m`` (3, m); None or no value: hide."""
        sd = None if sd_enu_m is None else np.asarray(sd_enu_m, dtype=float)
        centre = np.asarray(centre_enu, dtype=float)
        if sd is None or not np.isfinite(sd[:2]).all() or not np.isfinite(centre).all():
            self.hide()
            return
        self.sd_enu_m = sd
        self.item.setData(pos=enu_to_gl(ellipse_and_bar_segments_enu(centre, np.nan_to_num(sd))))
        if not self.item.visible():
            self.item.setVisible(True)

    def hide(self) -> None:
        self.sd_enu_m = None
        if self.item.visible():
            self.item.setVisible(False)


class PositionBands:
    """±2σ bands around the E, N and U curves of the position plot (a replay's whole log)."""

    def __init__(self, plot: pg.PlotItem):
        self.plot = plot
        self.items = []
        self.low_m: list[
            np.ndarray
        ] = []  # per axis, what is drawn: the band's lower and upper edges (m)
        self.high_m: list[np.ndarray] = []
        self.time_s = np.zeros(0)
        for colour in (X_COLOUR, Y_COLOUR, Z_COLOUR):
            item = pg.QtWidgets.QGraphicsPathItem()
            item.setBrush(pg.mkBrush(_qcolour(colour, 55)))
            item.setPen(pg.mkPen(None))
            item.setZValue(-5)  # under the curves
            plot.addItem(item)
            self.items.append(item)
        self.hide()

    def show(self, time_s, pos_m, sd_m) -> None:
        """The bands of positions ``pos_m`` (n, 3, as drawn) with σ ``sd_m`` (n, 3); None: hidden."""
        if sd_m is None or not len(time_s):
            self.hide()
            return
        keep = _thinned(len(time_s), MAX_BAND_POINTS)
        t = np.asarray(time_s, dtype=float)[keep]
        self.time_s, self.low_m, self.high_m = t, [], []
        for axis, item in enumerate(self.items):
            centre, half = (
                np.asarray(pos_m, float)[keep, axis],
                SIGMAS * np.asarray(sd_m, float)[keep, axis],
            )
            known = np.isfinite(centre) & np.isfinite(half)
            self.low_m.append(centre - half)
            self.high_m.append(centre + half)
            outline = np.concatenate(
                [
                    np.column_stack([t, centre + half])[known],
                    np.column_stack([t, centre - half])[known][::-1],
                ]
            )
            item.setPath(_polygon_path(outline))
            item.setVisible(True)

    def hide(self) -> None:
        self.time_s, self.low_m, self.high_m = np.zeros(0), [], []
        for item in self.items:
            item.setPath(QtGui.QPainterPath())
            item.setVisible(False)

    @property
    def visible(self) -> bool:
        return any(item.isVisible() for item in self.items)


def _polygon_path(points) -> QtGui.QPainterPath:
    """A closed polygon through ``points`` (m, 2), filled by the winding rule."""
    return _polygons_path([points])


def _polygons_path(polygons) -> QtGui.QPainterPath:
    """Closed polygons (each (m, 2)) in one path, filled by the winding rule."""
    path = QtGui.QPainterPath()
    path.setFillRule(QtCore.Qt.FillRule.WindingFill)
    for points in polygons:
        if len(points):
            path.addPolygon(
                QtGui.QPolygonF([QtCore.QPointF(float(a), float(b)) for a, b in points])
            )
            path.closeSubpath()
    return path


def band_pieces(x, y, half_x, half_y, ellipse_every: int = 10) -> list[np.ndarray]:
    """The band swept along the path (x, y) by the ellipses of semi-axes (half_x, half_y), as
    polygons (each (m, 2), all counter-clockwise, so that filled with the winding rule they cover
    their union, however the path crosses or retraces itself): between each point and the next
    the quadrilateral of the ellipses' reach across the path, and every ``ellipse_every``-th
    point (and the last) its whole ellipse, which rounds the turns and the ends."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    half_x, half_y = np.asarray(half_x, float), np.asarray(half_y, float)
    pieces = []
    if len(x) >= 2:
        dx, dy = np.diff(x), np.diff(y)
        length = np.hypot(dx, dy)
        moving = length > 1e-12
        nx = np.where(moving, -dy / np.where(moving, length, 1.0), 0.0)
        ny = np.where(moving, dx / np.where(moving, length, 1.0), 1.0)
        for i in np.flatnonzero(moving):
            reach = [
                np.hypot(half_x[j] * nx[i], half_y[j] * ny[i]) for j in (i, i + 1)
            ]  # support distance
            quad = np.array(
                [
                    [x[i] - reach[0] * nx[i], y[i] - reach[0] * ny[i]],
                    [x[i + 1] - reach[1] * nx[i], y[i + 1] - reach[1] * ny[i]],
                    [x[i + 1] + reach[1] * nx[i], y[i + 1] + reach[1] * ny[i]],
                    [x[i] + reach[0] * nx[i], y[i] + reach[0] * ny[i]],
                ]
            )
            pieces.append(quad)  # right side forward, left side back: counter-clockwise
    stamps = sorted(
        set(range(0, len(x), max(1, ellipse_every))) | ({len(x) - 1} if len(x) else set())
    )
    for i in stamps:
        pieces.append(
            ellipse_enu((x[i], y[i], 0.0), half_x[i], half_y[i], sigmas=1.0, points=24)[:-1, :2]
        )
    return pieces


class XYUncertainty:
    """In an XY plot of the map (pos N against pos E, either way round): the 2σ band along the
    stretch drawn and the ellipse at the dot. Other pairs of channels: nothing."""

    PAIRS = {("pos_m_x", "pos_m_y"): (0, 1), ("pos_m_y", "pos_m_x"): (1, 0)}

    def __init__(self, plot_widget: pg.PlotWidget, x_column: str, y_column: str):
        self.axes = self.PAIRS.get((x_column, y_column))
        self.band_pieces: list[np.ndarray] = []  # what the band is drawn of (polygons, plot units)
        self.ellipse_xy: np.ndarray | None = None
        if self.axes is None:
            return
        self.band = QtGui.QPainterPath()
        self.band_item = pg.QtWidgets.QGraphicsPathItem()
        self.band_item.setBrush(pg.mkBrush(_qcolour(ELLIPSE_COLOUR, 50)))
        self.band_item.setPen(pg.mkPen(None))
        self.band_item.setZValue(-5)
        plot_widget.addItem(self.band_item)
        self.ellipse = plot_widget.plot([], [], pen=pg.mkPen(ELLIPSE_COLOUR, width=1.5))

    def show(self, column, rows: slice, current: int | None) -> None:
        """From the display-frame columns ``column(name)``: the band over ``rows``, the ellipse at
        sample ``current``; hidden when the results have no σ."""
        if self.axes is None:
            return
        try:
            sd = [np.asarray(column(SD_COLUMNS[axis]), dtype=float) for axis in self.axes]
        except KeyError:
            sd = None
        if sd is None or not np.isfinite(sd[0][rows]).any():
            self.hide()
            return
        east, north = (np.asarray(column(name), dtype=float) for name in ("pos_m_x", "pos_m_y"))
        x, y = (east, north) if self.axes == (0, 1) else (north, east)
        keep = np.arange(rows.start, rows.stop)[_thinned(rows.stop - rows.start, MAX_BAND_POINTS)]
        known = (
            np.isfinite(x[keep])
            & np.isfinite(y[keep])
            & np.isfinite(sd[0][keep])
            & np.isfinite(sd[1][keep])
        )
        keep = keep[known]
        self.band_pieces = band_pieces(x[keep], y[keep], SIGMAS * sd[0][keep], SIGMAS * sd[1][keep])
        self.band_item.setPath(_polygons_path(self.band_pieces))
        self.band_item.setVisible(True)
        if (
            current is not None
            and np.isfinite([x[current], y[current], sd[0][current], sd[1][current]]).all()
        ):
            ring = ellipse_enu((x[current], y[current], 0.0), sd[0][current], sd[1][current])
            self.ellipse_xy = ring[:, :2]
            self.ellipse.setData(ring[:, 0], ring[:, 1])
        else:
            self.ellipse_xy = None
            self.ellipse.setData([], [])

    def hide(self) -> None:
        if self.axes is None:
            return
        self.band_pieces = []
        self.ellipse_xy = None
        self.band_item.setVisible(False)
        self.ellipse.setData([], [])


def _thinned(count: int, most: int) -> slice:
    step = max(1, -(-count // most))
    return slice(0, count, step)


def _qcolour(hex_colour: str, alpha: int) -> QtGui.QColor:
    colour = QtGui.QColor(hex_colour)
    colour.setAlpha(alpha)
    return colour


def _rgba(hex_colour: str, alpha: float) -> tuple[float, float, float, float]:
    colour = QtGui.QColor(hex_colour)
    return (colour.redF(), colour.greenF(), colour.blueF(), alpha)
