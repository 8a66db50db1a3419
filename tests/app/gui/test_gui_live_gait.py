"""Live, a foot-mounted walk's gait in the status bar (imuscope.app.gui.live_gait): its cadence and stride
length over the newest seconds, as imuscope.core.motion.gait finds them; nothing while the board is not walking."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")


def test_a_walk_shows_its_cadence_and_stride_length_live(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=walk&realtime=1&seed=2")  # 1.4 m every 1.1 s
    window.set_zupt_preset("foot")  # the stances hold the foot still: the stride lengths are right
    qtbot.waitUntil(lambda: window.live_gait.gait is not None, timeout=30000)
    gait = window.live_gait.gait
    assert gait.cadence_strides_per_min == pytest.approx(60 / 1.1, abs=1.0)
    assert gait.stride_length_m == pytest.approx(1.4, abs=0.1)
    text = window.live_gait.label.text()
    assert (
        window.live_gait.label.isVisible()
        and text.startswith("walking: 5")
        and " m a stride" in text
    )


def test_standing_still_shows_no_gait(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=rest&realtime=1&seed=2")
    qtbot.waitUntil(lambda: window.plot_buffer.count > 500, timeout=20000)
    qtbot.wait(2500)  # a check has run
    assert window.live_gait.gait is None and not window.live_gait.label.isVisible()
