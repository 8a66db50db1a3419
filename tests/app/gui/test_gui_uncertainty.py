"""The INS's position uncertainty drawn in the window: the 2σ ellipse and the vertical bar at the
board in the 3D view (read back from the GL item's vertices, through the one frame mapping),
the ±2σ bands of the position plot, the band and the ellipse of the XY map; nothing drawn for
an engine that gives no σ."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyqtgraph.opengl")

from pyqtgraph.Qt import QtCore  # noqa: E402

from imuscope.app.gui.uncertainty_view import ELLIPSE_POINTS, SIGMAS  # noqa: E402
from imuscope.core.frames import gl_to_enu  # noqa: E402
from tests.support.recordings import simulated_log  # noqa: E402


@pytest.fixture(scope="module")
def walk_log(tmp_path_factory):
    """A 20 s simulated foot-mounted walk: the automatic detector runs the INS on it."""
    return simulated_log(
        tmp_path_factory.mktemp("walk") / "walk.csv", "walk", 20.0, seed=3, serial="SIM-1056"
    )


def test_the_ellipse_and_the_bar_at_the_board_are_two_sigma_of_the_filter(replay, walk_log):
    window = replay(walk_log)
    assert window.loaded.engine == "ins"
    sd_all = window.loaded.results.diagnostics["pos_sd_m"]
    for at_s in (3.0, 9.0, 16.0):  # σ grows through the walk: each cursor's own
        window.replay.seek(window.clock.start_s + at_s)
        index = window.clock.index()
        sd, centre = sd_all[index], window.session.replay_pos[index]
        item = window.scene.uncertainty.item
        assert item.visible() and np.allclose(window.scene.uncertainty.sd_enu_m, sd)
        vertices = gl_to_enu(item.pos)  # drawn in GL (E, U, −N): back to ENU
        ring, bar = vertices[: 2 * ELLIPSE_POINTS], vertices[2 * ELLIPSE_POINTS :]
        assert np.allclose(ring[:, 2], centre[2])  # in the horizontal plane through the board
        assert np.allclose(
            ring[:, :2].max(axis=0) - ring[:, :2].min(axis=0), 2 * SIGMAS * sd[:2], rtol=1e-3
        )
        assert np.allclose(
            (ring[:, :2].max(axis=0) + ring[:, :2].min(axis=0)) / 2, centre[:2], atol=1e-9
        )
        assert np.allclose(bar[:2, 2], [centre[2] - SIGMAS * sd[2], centre[2] + SIGMAS * sd[2]])
        assert np.allclose(bar[:2, :2], centre[:2])  # vertical, through the board
    assert (
        sd_all[window.clock.index(), 0]
        > 3 * sd_all[np.searchsorted(window.loaded.results.time_s, 3.0), 0]
    )


def test_the_position_plot_and_the_map_draw_the_two_sigma_band(replay, walk_log, qtbot):
    window = replay(walk_log)
    results = window.loaded.results
    sd, pos = results.diagnostics["pos_sd_m"], window.session.replay_pos
    bands = window.replay.bands
    assert bands.visible
    rows = np.searchsorted(results.time_s, bands.time_s)
    for axis in range(3):
        assert np.allclose(bands.high_m[axis] - bands.low_m[axis], 2 * SIGMAS * sd[rows, axis])
        assert np.allclose((bands.high_m[axis] + bands.low_m[axis]) / 2, pos[rows, axis])
        drawn = bands.items[axis].path().boundingRect()
        assert drawn.top() == pytest.approx(np.min(bands.low_m[axis]), abs=1e-6)
        assert drawn.bottom() == pytest.approx(np.max(bands.high_m[axis]), abs=1e-6)

    window.replay.seek(window.clock.start_s + 12.0)
    xy = window.xy.open_xy_plot("pos_m_x", "pos_m_y", True, whole=True)
    index = window.clock.index()
    drawn_x, drawn_y = xy.uncertainty.ellipse.getData()
    assert np.ptp(drawn_x) == pytest.approx(2 * SIGMAS * sd[index, 0], rel=1e-3)
    assert np.ptp(drawn_y) == pytest.approx(2 * SIGMAS * sd[index, 1], rel=1e-3)
    assert np.mean([drawn_x.max(), drawn_x.min()]) == pytest.approx(pos[index, 0], abs=1e-9)
    band = xy.uncertainty.band_item.path()
    assert xy.uncertainty.band_item.isVisible()
    for row in range(
        0, len(pos), 97
    ):  # the band covers each sample's ellipse, however the walk retraces itself
        for angle in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            inside = (
                pos[row, 0] + 0.8 * SIGMAS * sd[row, 0] * np.cos(angle),
                pos[row, 1] + 0.8 * SIGMAS * sd[row, 1] * np.sin(angle),
            )
            assert band.contains(QtCore.QPointF(*inside)), (row, angle)
    far = (pos[:, 0].max() + 3 * SIGMAS * sd[:, 0].max() + 1.0, pos[:, 1].max())
    assert not band.contains(QtCore.QPointF(*far))  # and no more than the ellipses swept


def test_nothing_is_drawn_for_results_without_a_standard_deviation(
    replay, walk_log, qtbot, tmp_path
):
    short = simulated_log(
        tmp_path / "short.csv", "figure8", 1.5, seed=1
    )  # too short for the INS: smooth, no σ
    window = replay(short)
    assert "pos_sd_m" not in window.loaded.results.diagnostics
    window.replay.seek(window.clock.start_s + 1.0)
    xy = window.xy.open_xy_plot("pos_m_x", "pos_m_y", True)
    assert not window.scene.uncertainty.item.visible() and not window.replay.bands.visible
    assert (
        not xy.uncertainty.band_item.isVisible()
        and len(xy.uncertainty.ellipse.getData()[0] or []) == 0
    )
    other = window.xy.open_xy_plot("vel_mps_x", "vel_mps_y", False)  # not a map: no band at all
    assert other.uncertainty.axes is None
    with qtbot.waitSignal(window.replay.log_loaded, timeout=120000):  # the walk after it: drawn
        window.replay.open_files([walk_log])
    window.replay.seek(window.clock.start_s + 10.0)
    qtbot.waitUntil(lambda: xy.uncertainty.band_item.isVisible(), timeout=5000)
    assert window.scene.uncertainty.item.visible() and window.replay.bands.visible
