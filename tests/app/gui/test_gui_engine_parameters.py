"""Device → Engine parameters…: a value set in the dialog is what the loaded log, the live
pipeline, the compared engine and the scores run with; a wrong value waits to be mended; the
values are remembered."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.app.gui import backend  # noqa: E402
from imuscope.app.settings import load_settings  # noqa: E402
from imuscope.core.fusion import ENGINES  # noqa: E402


def _dialog(window):
    window.tuning.engine_params_action.trigger()
    return window.tuning.engine_params_dialog


def _hand_detector(window, qtbot):
    """The hand-held detector chosen: a loaded log runs the engine box's engine (not the INS the
    automatic detector may pick), whose parameters these tests set."""
    window.set_zupt_preset("hand")
    qtbot.waitUntil(
        lambda: window.loaded.zupt_preset == "hand" and window.loaded.engine == "default",
        timeout=60000,
    )


def test_a_value_set_on_a_replay_reprocesses_the_log_with_it(replay, sim_log, qtbot):
    window = replay(sim_log)
    _hand_detector(window, qtbot)
    dialog = _dialog(window)
    assert dialog.owner == "smooth"  # "default" on a loaded log is the offline smoother
    assert dialog.values_by_owner() == {}
    dialog.set_text("tauMag", "10")
    dialog.set_text("restBiasEstEnabled", "false")
    assert dialog._labels["tauMag"].font().bold() and not dialog._labels["tauAcc"].font().bold()
    dialog.accept()
    qtbot.waitUntil(
        lambda: window.loaded.engine == "smooth:tauMag=10,restBiasEstEnabled=false", timeout=60000
    )
    expected = backend.process_whole_block(
        window.loaded.block,
        "smooth:tauMag=10,restBiasEstEnabled=false",
        window.loaded.zupt,
        window.loaded.profile,
    )
    np.testing.assert_array_equal(window.loaded.results.quat, expected.quat)
    default = backend.process_whole_block(
        window.loaded.block, "smooth", window.loaded.zupt, window.loaded.profile
    )
    assert np.max(np.abs(expected.quat - default.quat)) > 1e-4
    assert "engine smooth:tauMag=10,restBiasEstEnabled=false" in window.counters_label.text()
    assert window.settings.engine_params == {
        "smooth": {"tauMag": 10.0, "restBiasEstEnabled": False}
    }
    assert load_settings().engine_params == window.settings.engine_params  # saved at once


def test_a_wrong_value_is_named_and_ok_waits(replay, sim_log, qtbot):
    window = replay(sim_log)
    dialog = _dialog(window)
    ok = dialog.buttons.button(dialog.buttons.StandardButton.Ok)
    dialog.set_text("tauAcc", "-2")
    assert "tauAcc = -2 is outside its range 0.01 … 1000 s" in dialog.message.text()
    assert not ok.isEnabled()
    dialog.accept()
    assert dialog.isVisible()  # nothing taken while a value is wrong
    dialog.set_text("tauAcc", "quick")
    assert "tauAcc is a number, not 'quick'" in dialog.message.text()
    dialog.set_text("tauAcc", "2")
    assert ok.isEnabled() and dialog.message.text() == ""
    assert dialog.values_by_owner() == {"smooth": {"tauAcc": 2.0}}
    dialog.restore_defaults()
    assert dialog.values_by_owner() == {} and dialog._editors["tauAcc"].text() == "3"
    dialog.reject()
    assert window.settings.engine_params == {}


def test_each_engine_keeps_its_own_values_in_the_dialog(replay, sim_log, qtbot):
    window = replay(sim_log)
    dialog = _dialog(window)
    dialog.set_text("tauMag", "12")
    dialog.owner_box.setCurrentIndex(dialog.owner_box.findData("fusion"))
    assert [dialog._labels[p.name].text() for p in ENGINES["fusion"].parameters][0] == "gain"
    dialog.set_text("gain", "0.25")
    dialog.owner_box.setCurrentIndex(dialog.owner_box.findData("seed-compass"))
    assert list(dialog._editors) == ["init_samples"]
    dialog.owner_box.setCurrentIndex(dialog.owner_box.findData("smooth"))
    assert dialog._editors["tauMag"].text() == "12"
    assert dialog.values_by_owner() == {"smooth": {"tauMag": 12.0}, "fusion": {"gain": 0.25}}


def test_the_compared_engine_and_the_scores_run_with_their_parameters(replay, sim_log, qtbot):
    window = replay(sim_log)
    window.compare_choice.setCurrentIndex(window.compare_choice.findData("vqf"))
    window._on_compare_engine(window.compare_choice.currentIndex())
    qtbot.waitUntil(lambda: "vqf" in window.loaded.compare_results, timeout=60000)
    before = window.loaded.compare_results["vqf"].quat.copy()
    engine = window.loaded.engine
    window.tuning.set_engine_params({"vqf": {"tauMag": 2.0}})
    assert window.loaded.engine == engine  # the loaded log's engine is not vqf: not processed again
    qtbot.waitUntil(lambda: "vqf" in window.loaded.compare_results, timeout=60000)
    after = window.loaded.compare_results["vqf"]
    expected = backend.process_whole_block(
        window.loaded.block, "vqf:tauMag=2", window.loaded.zupt, window.loaded.profile
    )
    np.testing.assert_array_equal(after.quat, expected.quat)
    assert np.max(np.abs(after.quat - before)) > 1e-4

    with qtbot.waitSignal(window.scores.scores_shown, timeout=120000) as shown:
        window.scores.score_action.trigger()
    engines = [s.engine for s in shown.args[0].scores]
    assert engines == [("vqf:tauMag=2" if name == "vqf" else name) for name in ENGINES]
    dialog = shown.args[0]
    dialog.table.selectRow(engines.index("vqf:tauMag=2"))
    dialog.use_button.click()
    qtbot.waitUntil(lambda: window.loaded.engine == "vqf:tauMag=2", timeout=60000)
    assert window.engine_box.currentData() == "vqf"


def test_live_the_pipeline_runs_the_online_engine_with_its_parameters(make_window, qtbot):
    window = make_window()
    qtbot.waitUntil(
        lambda: window.mode == "live" and window.live_view.pipeline is not None, timeout=20000
    )
    assert window.live_view.pipeline.engine.spec == "tuned"
    dialog = _dialog(window)
    assert dialog.owner == "tuned"  # "default" live is the online engine
    dialog.set_text("tauAcc", "1.5")
    dialog.accept()
    assert window.live_view.pipeline.engine.spec == "tuned:tauAcc=1.5"
    assert (
        window.live_view.pipeline.engine._vqf is None
        or window.live_view.pipeline.engine._vqf.params["tauAcc"] == 1.5
    )
    assert "fusion: tuned:tauAcc=1.5" in window.pipeline_label.text()
    qtbot.waitUntil(lambda: window.live_view.pipeline.engine._vqf is not None, timeout=20000)
    assert window.live_view.pipeline.engine._vqf.params["tauAcc"] == 1.5


def test_remembered_values_apply_at_the_next_start_and_bad_ones_are_left_out(
    make_window, qtbot, tmp_path
):
    from imuscope.app.settings import save_settings

    settings = load_settings()
    settings.engine = "fusion"
    settings.engine_params = {"fusion": {"gain": 0.3, "magnetic_rejection_deg": 900.0, "beta": 1.0}}
    save_settings(settings)
    window = make_window()
    qtbot.waitUntil(
        lambda: window.mode == "live" and window.live_view.pipeline is not None, timeout=20000
    )
    assert (
        window.live_view.pipeline.engine.spec == "fusion:gain=0.3"
    )  # out of range and unknown: the defaults


# --- ZUPT → Detector thresholds… ---------------------------------------------------------------
def test_detector_thresholds_reprocess_the_log_and_rescale_the_detector_plot(
    replay, sim_log, qtbot
):
    window = replay(sim_log)
    _hand_detector(window, qtbot)
    before = window.loaded.results.stationary.copy()
    gyro_ratio = window.session.replay_columns["zupt_gyro_ratio"].copy()
    window.tuning.detector_action.trigger()
    dialog = window.tuning.detector_dialog
    assert dialog.owner == "hand" and [
        dialog.owner_box.itemData(i) for i in range(dialog.owner_box.count())
    ] == ["hand", "foot"]
    assert dialog._editors["gyro_threshold_dps"].text() == "8"
    dialog.set_text("gyro_threshold_dps", "4")
    dialog.accept()
    qtbot.waitUntil(lambda: window.loaded.zupt_preset == "hand:gyro_threshold_dps=4", timeout=60000)
    assert window.settings.zupt_params == {"hand": {"gyro_threshold_dps": 4.0}}
    assert window.loaded.results.stationary.sum() < before.sum()
    assert np.all(
        before[window.loaded.results.stationary]
    )  # a stricter detector: a subset of the stillness
    # the plot shows the statistic as a multiple of the new threshold: twice what it was (below the clip)
    shown = window.session.replay_columns["zupt_gyro_ratio"]
    low = gyro_ratio < 1.0
    np.testing.assert_allclose(shown[low], 2.0 * gyro_ratio[low], rtol=1e-12)
    assert ", ZUPT hand:gyro_threshold_dps=4" in window.counters_label.text()


def test_foot_thresholds_apply_when_the_foot_preset_is_chosen_live(make_window, qtbot):
    window = make_window()
    qtbot.waitUntil(
        lambda: window.mode == "live" and window.live_view.pipeline is not None, timeout=20000
    )
    window.tuning.set_zupt_params({"foot": {"gyro_threshold_dps": 40.0}})
    assert (
        window.live_view.pipeline.params.gyro_threshold_dps == 8.0
    )  # the hand preset is in use: unchanged
    window.set_zupt_preset("foot")
    assert (
        window.live_view.pipeline.params.gyro_threshold_dps == 40.0
        and window.live_view.pipeline.params.window_s == 0.05
    )
    assert "ZUPT foot:gyro_threshold_dps=40" in window.pipeline_label.text()


# --- Replay → Tune an engine… ------------------------------------------------------------------
def test_suggested_values_spread_around_the_value_in_force_within_range():
    from imuscope.app.gui.tune_dialog import suggested_values

    parameters = {p.name: p for cls in ENGINES.values() for p in cls.parameters}
    assert suggested_values(parameters["gain"], 0.5) == "0.125,0.25,0.5,1,2"
    assert suggested_values(parameters["window_samples"], 10) == "2,5,10,20,40"
    assert suggested_values(parameters["restBiasEstEnabled"], True) == "true,false"
    assert (
        suggested_values(parameters["biasVerticalForgettingFactor"], 0.5) == "0.125,0.25,0.5,1"
    )  # ≤ 1


def test_tuning_scores_each_value_and_the_row_chosen_is_put_in_force(replay, sim_log, qtbot):
    from imuscope.core.analysis.scoring import score_engine

    window = replay(sim_log)
    dialog = window.scores.tune_engine()
    assert dialog.engine == "smooth" and dialog.parameter_box.currentData() == "tauAcc"
    assert dialog.values_edit.text() == "0.75,1.5,3,6,12"  # around its 3 s
    dialog.choose("smooth", "tauMag")
    assert dialog.values_edit.text() == "5,10,20,40,80"  # around its 20 s
    dialog.choose("smooth", "tauMag", "10,20,40")
    with qtbot.waitSignal(window.scores.scores_shown, timeout=120000) as shown:
        dialog.accept()
    scores = shown.args[0].scores
    assert [s.engine for s in scores] == ["smooth:tauMag=10", "smooth", "smooth:tauMag=40"]
    loaded = window.loaded
    for score in scores:
        expected = score_engine(
            loaded.block, score.engine, loaded.profile, offline=True, zupt=loaded.zupt
        )
        assert score.total_rmse_deg == pytest.approx(expected.total_rmse_deg, rel=1e-12)
    scores_dialog = shown.args[0]
    title, xs, ys = (
        scores_dialog.chart_figures
    )  # the chart under the table: the error against the value
    assert title == "total°" and xs == [10.0, 20.0, 40.0]
    assert ys == [s.total_rmse_deg for s in scores]
    scores_dialog.table.selectRow(2)
    scores_dialog.use_button.click()
    qtbot.waitUntil(lambda: window.loaded.engine == "smooth:tauMag=40", timeout=60000)
    assert window.settings.engine_params == {"smooth": {"tauMag": 40.0}}
    assert window.engine_box.currentData() == "smooth"


def test_tuning_refuses_values_out_of_range(replay, sim_log):
    window = replay(sim_log)
    dialog = window.scores.tune_engine()
    dialog.choose("fusion", "gain", "0.5,-1")
    dialog.accept()
    assert (
        "engine 'fusion': gain = -1 is outside its range 0 … 10" in dialog.message.text()
        and dialog.isVisible()
    )


def test_tuning_the_detector_scores_each_threshold_and_puts_the_chosen_one_in_force(
    replay, sim_log, qtbot
):
    from imuscope.app.gui.tune_dialog import DETECTOR_PREFIX
    from imuscope.core.analysis.scoring import score_engine
    from imuscope.core.motion.zupt import with_zupt_preset

    window = replay(sim_log)
    dialog = window.scores.tune_engine()
    dialog.choose(DETECTOR_PREFIX + "hand", "gyro_threshold_dps")
    assert dialog.values_edit.text() == "2,4,8,16,32"
    dialog.choose(DETECTOR_PREFIX + "hand", "gyro_threshold_dps", "4,8")
    with qtbot.waitSignal(window.scores.scores_shown, timeout=120000) as shown:
        dialog.accept()
    scores_dialog = shown.args[0]
    assert [s.label for s in scores_dialog.scores] == [
        "smooth [hand:gyro_threshold_dps=4]",
        "smooth [hand]",
    ]
    title, xs, _ = (
        scores_dialog.chart_figures
    )  # the attitude is the same: the position error is charted
    assert title in ("pos RMSE m", "pos end m") and xs == [4.0, 8.0]
    loaded = window.loaded
    for score in scores_dialog.scores:
        expected = score_engine(
            loaded.block,
            "smooth",
            with_zupt_preset(loaded.profile, score.detector),
            offline=True,
            zupt=True,
        )
        assert score.position_final_m == pytest.approx(expected.position_final_m, rel=1e-12)
        assert scores_dialog.value(score.label, "pos end m") != ""
    scores_dialog.table.selectRow(0)
    scores_dialog.use_button.click()
    qtbot.waitUntil(lambda: window.loaded.zupt_preset == "hand:gyro_threshold_dps=4", timeout=60000)
    assert window.settings.zupt_params == {"hand": {"gyro_threshold_dps": 4.0}}
    assert window.settings.engine == "default"  # the engine in use stays as it was


def test_apply_puts_the_values_in_force_and_keeps_the_dialog_open(make_window, qtbot):
    window = make_window()
    qtbot.waitUntil(
        lambda: window.mode == "live" and window.live_view.pipeline is not None, timeout=20000
    )
    window.scores.use_engine("default")
    dialog = _dialog(window)
    apply = dialog.buttons.button(dialog.buttons.StandardButton.Apply)
    dialog.set_text("tauMag", "0")
    assert not apply.isEnabled()
    dialog.set_text("tauMag", "12")
    apply.click()
    assert window.live_view.pipeline.engine.spec == "tuned:tauMag=12" and dialog.isVisible()
    dialog.set_text("tauMag", "15")
    apply.click()
    assert window.live_view.pipeline.engine.spec == "tuned:tauMag=15"
    dialog.reject()  # Cancel after Apply: what was applied stays
    assert window.settings.engine_params == {"tuned": {"tauMag": 15.0}}


def test_live_a_change_of_processing_is_marked_in_the_plots(make_window, qtbot):
    window = make_window()
    qtbot.waitUntil(lambda: window.mode == "live" and window.plot_buffer.count > 50, timeout=20000)
    window.scores.use_engine("default")
    window.set_zupt_preset("hand")  # the hand detector's thresholds are set below
    window.tuning.set_engine_params({"tuned": {"tauMag": 12.0}})
    times, labels, _ = window.plots._marker_args
    assert labels[-1] == "tuned:tauMag=12" and times[-1] == pytest.approx(
        float(window.plot_buffer.time()[-1]), abs=0.2
    )
    window.tuning.set_zupt_params({"hand": {"gyro_threshold_dps": 4.0}})
    assert window.plots._marker_args[1][-1] == "ZUPT hand:gyro_threshold_dps=4"
    count = len(window.plots._marker_args[1])
    window.tuning.set_engine_params({"tuned": {"tauMag": 12.0}})  # nothing changed: no new line
    assert len(window.plots._marker_args[1]) == count


def test_the_pickers_say_which_engines_have_parameters_set(replay, sim_log):
    window = replay(sim_log)
    window.tuning.set_engine_params(
        {"vqf": {"tauMag": 15.0}, "smooth": {"tauMag": 30.0, "tauAcc": 2.0, "restThGyr": 1.5}}
    )
    texts = {
        window.engine_box.itemData(i): window.engine_box.itemText(i)
        for i in range(window.engine_box.count())
    }
    assert texts["vqf"] == "vqf (tauMag=15)" and texts["fusion"] == "fusion"
    assert texts["smooth"] == "smooth (3 parameters set)"  # too long to spell out
    assert texts["default"] == "default (tuned live, ins/smooth (3 parameters set) on logs)"
    compare = {
        window.compare_choice.itemData(i): window.compare_choice.itemText(i)
        for i in range(window.compare_choice.count())
    }
    assert compare["vqf"] == "compare: vqf (tauMag=15)"
    window.tuning.set_engine_params({})
    assert window.engine_box.itemText(window.engine_box.findData("vqf")) == "vqf"


def test_tuning_on_every_listed_log_charts_each_values_mean(make_window, qtbot, tmp_path):
    from imuscope.core.logs import open_log
    from imuscope.core.analysis.scoring import score_engine
    from tests.support.recordings import simulated_log

    logs = [simulated_log(tmp_path / f"trial{k}.csv", "figure8", 8.0, seed=k) for k in (1, 2)]
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(p) for p in logs])
    dialog = window.scores.tune_engine()
    assert dialog.can_score_every_log and "(2)" in dialog.every_log_box.text()
    dialog.choose("smooth", "tauAcc", "1,6")  # (8 s is too short for tauMag to tell)
    dialog.every_log_box.setChecked(True)
    with qtbot.waitSignal(window.scores.scores_shown, timeout=240000) as shown:
        dialog.accept()
    scores_dialog = shown.args[0]
    assert (
        "the mean of 2 logs" in scores_dialog.windowTitle() and scores_dialog.page_box.count() == 3
    )
    profile, zupt = window.loaded.profile, window.loaded.zupt
    expected = [
        np.mean(
            [
                score_engine(
                    open_log(p).read_all(), spec, profile, offline=True, zupt=zupt
                ).total_rmse_deg
                for p in logs
            ]
        )
        for spec in ("smooth:tauAcc=1", "smooth:tauAcc=6")
    ]
    title, xs, ys = scores_dialog.chart_figures  # the mean error against the value
    assert title == "total°" and xs == [1.0, 6.0]
    assert ys == pytest.approx(expected, rel=1e-9)
