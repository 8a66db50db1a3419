"""The compare box live: a second engine on the live samples, its attitude dashed in the attitude
plot and its trajectory in the 3D view, matched by sample time to the first engine's."""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.app.gui.live_compare import LiveComparison
from imuscope.core.motion.pipeline import LivePipeline
from imuscope.core.simulator import simulate


def test_the_second_engine_is_matched_by_sample_time():
    block = simulate("figure8", duration_s=4.0, seed=1)
    whole = LivePipeline("fusion").process(block)
    comparison = LiveComparison(LivePipeline("fusion"), "fusion")
    first = LivePipeline("seed")  # holds 5 samples back: released later than fusion
    matched_quat, matched_time = [], []
    for start in range(0, len(block), 37):
        piece = block.take(slice(start, start + 37))
        released = first.process(piece)
        comparison.process(piece)
        quat, pos = comparison.take(released.time_s)
        assert np.isfinite(quat).all() and np.isfinite(pos).all()  # fusion is ahead: always there
        matched_quat.append(quat)
        matched_time.append(released.time_s)
    times = np.concatenate(matched_time)
    index = np.searchsorted(whole.time_s, times)
    np.testing.assert_array_equal(np.concatenate(matched_quat), whole.quat[index])


def test_a_second_engine_behind_the_first_has_no_value_yet():
    block = simulate("rotate", duration_s=1.0, seed=2)
    comparison = LiveComparison(LivePipeline("seed"), "seed")
    comparison.process(block.take(slice(0, 100)))
    quat, _ = comparison.take(block.time_s[:100])
    assert np.isfinite(quat[:90]).all() and np.isnan(quat[-5:]).all()  # its look-ahead: 5 samples


@pytest.mark.gui
def test_live_a_second_engine_is_drawn_beside_the_first(make_window, qtbot):
    pytest.importorskip("pyqtgraph.opengl")
    window = make_window(device_url="sim://?scenario=rotate&seed=2&realtime=1")
    qtbot.waitUntil(lambda: window.mode == "live" and window.plot_buffer.count > 100, timeout=20000)
    assert window.compare_choice.isEnabled() and not window.transport.play_button.isEnabled()
    window.compare_choice.setCurrentIndex(window.compare_choice.findData("fusion"))
    window._on_compare_engine(window.compare_choice.currentIndex())
    assert (
        window.live_compare.comparison is not None
        and "· compare: fusion" in window.pipeline_label.text()
    )
    qtbot.waitUntil(
        lambda: np.isfinite(window.plot_buffer.column("cmp_yaw_deg")).sum() > 250, timeout=20000
    )
    yaw, other = window.plot_buffer.column("yaw_deg"), window.plot_buffer.column("cmp_yaw_deg")
    both = np.isfinite(yaw) & np.isfinite(other)
    difference = np.abs((yaw[both] - other[both] + 180.0) % 360.0 - 180.0)
    assert np.median(difference) < 10.0  # two engines on the same turns
    assert (
        np.max(
            np.abs(
                window.plot_buffer.column("cmp_roll_deg")[both]
                - window.plot_buffer.column("roll_deg")[both]
            )
        )
        > 0
    )
    qtbot.waitUntil(
        lambda: window.scene.trail_compare.visible() and window.scene.board_compare.visible(),
        timeout=10000,
    )

    window.tuning.set_engine_params(
        {"fusion": {"gain": 0.2}}
    )  # the compared engine runs with its parameters
    assert window.live_compare.comparison.pipeline.engine.spec == "fusion:gain=0.2"

    window.compare_choice.setCurrentIndex(0)
    window._on_compare_engine(0)
    assert window.live_compare.comparison is None and not window.scene.trail_compare.visible()
    qtbot.wait(100)
    assert not window.scene.board_compare.visible()
    assert "compare" not in window.pipeline_label.text()


@pytest.mark.gui
def test_live_an_engine_that_needs_the_whole_log_is_not_compared(make_window, qtbot):
    pytest.importorskip("pyqtgraph.opengl")
    window = make_window()
    qtbot.waitUntil(lambda: window.mode == "live", timeout=20000)
    window.compare_choice.setCurrentIndex(window.compare_choice.findData("smooth"))
    window._on_compare_engine(window.compare_choice.currentIndex())
    assert window.live_compare.comparison is None and window.compare_choice.currentIndex() == 0
    assert "offered on replays only" in window.statusBar().currentMessage()


@pytest.mark.gui
def test_the_comparison_restarts_with_the_first_engine_and_ends_with_the_connection(
    make_window, qtbot, sim_log
):
    pytest.importorskip("pyqtgraph.opengl")
    window = make_window()
    qtbot.waitUntil(lambda: window.mode == "live", timeout=20000)
    window.live_compare.set_choice("vqf")
    before = window.live_compare.comparison
    window.scores.use_engine("fusion")  # the engine box: both start again
    assert (
        window.live_compare.comparison is not before
        and window.live_compare.comparison.name == "vqf"
    )
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    assert window.live_compare.comparison is None and window.transport.play_button.isEnabled()


@pytest.mark.gui
def test_the_compared_attitude_is_an_outline_around_the_board(replay, sim_log, qtbot):
    pytest.importorskip("pyqtgraph.opengl")
    from imuscope.app.gui.scene3d import board_gl_matrix

    window = replay(sim_log)
    assert not window.scene.board_compare.visible()
    index = window.compare_choice.findData("@reference")
    window.compare_choice.setCurrentIndex(index)
    window._on_compare_engine(index)
    window.replay.seek(window.clock.start_s + 6.0)
    at = window.clock.index()
    assert window.scene.board_compare.visible()
    outline = np.array(window.scene.board_compare.transform().data()).reshape(4, 4).T
    expected = board_gl_matrix(window.loaded.block.true_quat[at], window.session.replay_pos[at])
    np.testing.assert_allclose(
        outline, expected, atol=1e-5
    )  # the reference's attitude, at the board
    window.compare_choice.setCurrentIndex(0)
    window._on_compare_engine(0)
    assert not window.scene.board_compare.visible()


@pytest.mark.gui
def test_the_engine_on_its_defaults_shows_what_the_parameters_changed(
    replay, make_window, sim_log, qtbot
):
    pytest.importorskip("pyqtgraph.opengl")
    from imuscope.core.session import backend
    from imuscope.app.gui.replay_mode import DEFAULTS_TRAIL

    window = replay(sim_log)
    window.set_zupt_preset(
        "hand"
    )  # the engine box's engine runs (the automatic detector would pick the INS)
    qtbot.waitUntil(
        lambda: window.loaded.zupt_preset == "hand" and window.loaded.engine == "default",
        timeout=60000,
    )
    window.tuning.set_engine_params({"smooth": {"tauMag": 5.0}})
    qtbot.waitUntil(lambda: window.loaded.engine == "smooth:tauMag=5", timeout=60000)
    index = window.compare_choice.findData(DEFAULTS_TRAIL)
    window.compare_choice.setCurrentIndex(index)
    window._on_compare_engine(index)
    qtbot.waitUntil(lambda: DEFAULTS_TRAIL in window.loaded.compare_results, timeout=60000)
    expected = backend.process_whole_block(
        window.loaded.block, "smooth", window.loaded.zupt, window.loaded.profile
    )
    np.testing.assert_array_equal(window.loaded.compare_results[DEFAULTS_TRAIL].quat, expected.quat)
    window.scores.use_engine(
        "vqf"
    )  # another engine on screen: its defaults are compared, computed again
    qtbot.waitUntil(
        lambda: window.loaded.engine == "vqf" and DEFAULTS_TRAIL in window.loaded.compare_results,
        timeout=60000,
    )
    vqf = backend.process_whole_block(
        window.loaded.block, "vqf", window.loaded.zupt, window.loaded.profile
    )
    np.testing.assert_array_equal(window.loaded.compare_results[DEFAULTS_TRAIL].quat, vqf.quat)
    window.close()

    live = make_window()
    qtbot.waitUntil(lambda: live.mode == "live", timeout=20000)
    live.scores.use_engine("default")  # the replay above left "vqf" in the settings
    live.tuning.set_engine_params({"tuned": {"tauAcc": 1.0}})
    live.live_compare.set_choice(DEFAULTS_TRAIL)
    assert (
        live.live_view.pipeline.engine.spec == "tuned:tauAcc=1"
        and live.live_compare.comparison.pipeline.engine.spec == "tuned"
    )
    assert "· compare: tuned" in live.pipeline_label.text()
