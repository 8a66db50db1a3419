"""The compass wizard's 3D scene: the readings on a unit sphere among the 100 coverage regions.

Built once (wireframe sphere, axes, region dots, reading cloud); each draw only replaces point
positions and colours. Positions are ENU, turned into OpenGL's frame by imuscope.core.frames.enu_to_gl.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph.opengl as gl

from imuscope.core.calibration.compass_quality import REGION_CENTRES
from imuscope.core.frames import enu_to_gl


def region_colours(counts: np.ndarray) -> np.ndarray:
    """RGBA per region: red empty, orange one reading, yellow two, green three or more."""
    colours = np.empty((len(counts), 4))
    colours[:] = (0.2, 0.75, 0.3, 0.9)
    colours[counts == 0] = (0.85, 0.2, 0.2, 0.9)
    colours[counts == 1] = (0.95, 0.55, 0.1, 0.9)
    colours[counts == 2] = (0.95, 0.85, 0.2, 0.9)
    return colours


def sphere_grid(parallels_deg=(-60, -30, 0, 30, 60), meridians=12, steps: int = 72) -> np.ndarray:
    """Line segments (2K, 3) of a unit-sphere grid: parallels and meridians (for mode='lines')."""
    segments = []
    angles = np.linspace(0, 2 * np.pi, steps + 1)
    for lat in np.radians(parallels_deg):
        ring = np.column_stack(
            [
                np.cos(lat) * np.cos(angles),
                np.cos(lat) * np.sin(angles),
                np.full_like(angles, np.sin(lat)),
            ]
        )
        segments.append(np.repeat(ring, 2, axis=0)[1:-1])
    half = np.linspace(-np.pi / 2, np.pi / 2, steps // 2 + 1)
    for lon in np.linspace(0, 2 * np.pi, meridians, endpoint=False):
        arc = np.column_stack(
            [np.cos(half) * np.cos(lon), np.cos(half) * np.sin(lon), np.sin(half)]
        )
        segments.append(np.repeat(arc, 2, axis=0)[1:-1])
    return np.vstack(segments)


class CompassScene(gl.GLViewWidget):
    """The wizard's view of a imuscope.core.calibration.compass.CompassCapture: its readings scaled to
    the unit sphere (blue; magenta: trimmed outliers) and how many fall in each region."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setBackgroundColor((20, 22, 28))
        self.setCameraPosition(distance=3.2, elevation=20, azimuth=35)
        self.setMinimumSize(560, 520)
        self.sphere_item = gl.GLLinePlotItem(
            pos=enu_to_gl(sphere_grid()),
            mode="lines",
            color=(0.55, 0.62, 0.75, 0.45),
            width=1.0,
            antialias=True,
            glOptions="translucent",
        )
        self.addItem(self.sphere_item)
        axes = gl.GLAxisItem()
        axes.setSize(1.3, 1.3, 1.3)
        self.addItem(axes)
        self.regions_item = gl.GLScatterPlotItem(
            pos=enu_to_gl(REGION_CENTRES),
            color=region_colours(np.zeros(100)),
            size=10.0,
            pxMode=True,
            glOptions="translucent",
        )
        self.addItem(self.regions_item)
        self.points_item = gl.GLScatterPlotItem(
            pos=np.zeros((1, 3)),
            color=(0.55, 0.8, 1.0, 0.0),
            size=4.0,
            pxMode=True,
            glOptions="translucent",
        )
        self.addItem(self.points_item)

    def draw(self, capture, corrected: bool) -> None:
        """Show the capture's readings, corrected by its fit when ``corrected`` and the fit is
        plausible, else raw."""
        if not len(capture.mag):
            self.points_item.setData(pos=np.zeros((1, 3)), color=(0, 0, 0, 0))
            self.regions_item.setData(color=region_colours(np.zeros(100)))
            return
        if corrected and capture.fit is not None and capture.plausible:
            points = capture.corrected() / capture.fit.correction.field_gauss
        else:  # raw; an implausible fit's radius would blow the noise up to the sphere
            scale = (
                capture.fit.fitted_field_gauss
                if capture.fit is not None and capture.plausible
                else max(float(np.median(np.linalg.norm(capture.mag, axis=1))), 1e-6)
            )
            points = capture.mag / scale
        colours = np.tile((0.55, 0.8, 1.0, 0.95), (len(points), 1))
        if capture.fit is not None:
            colours[~capture.fit.inliers[: len(points)]] = (1.0, 0.3, 0.9, 0.95)  # trimmed outliers
        self.points_item.setData(pos=enu_to_gl(points), color=colours)
        self.regions_item.setData(color=region_colours(capture.region_counts()))
