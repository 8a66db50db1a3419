"""The auto default in the window: a dropped log runs what ``imuscope process LOG`` runs with no
flags (the same results file), the banner and the status line say what was chosen and why, and
an explicit detector still wins."""

from __future__ import annotations

import pytest

pytest.importorskip("pyqtgraph.opengl")

from imuscope.app.cli import main as cli  # noqa: E402


def _walk():
    from tests.support.data import shared_data

    walk = shared_data() / "xio-gait" / "short_walk.csv"
    if not walk.exists():
        pytest.skip(f"shared data file {walk} not found (set IMUSCOPE_SHARED_DATA)")
    return walk


def _exported(window, qtbot, path):
    with qtbot.waitSignal(window.exports.results_exported, timeout=30000):
        window.exports.export_results_csv(str(path))
    return path.read_bytes()


def test_a_dropped_walk_runs_the_ins_the_cli_runs_with_no_flags_and_says_why(
    make_window, qtbot, tmp_path
):
    walk = _walk()
    window = make_window(start_live=False)
    assert window.settings.zupt_preset == "auto" and window.zupt_preset_actions["auto"].isChecked()
    with qtbot.waitSignal(window.replay.log_loaded, timeout=120000):
        window.replay.open_files([walk])
    assert (
        window.loaded.engine == "ins"
        and window.loaded.mounting["mounting"]["kind"] == "foot-mounted walk"
    )
    text = window.banner_text()
    assert (
        "automatic detector — a foot-mounted walk" in text
        and "strides" in text
        and "shoe threshold" in text.lower()
    )
    assert (
        not window.banner.action_button.isVisible()
    )  # no foot-preset advice: the walk got its detector
    assert "auto: foot-mounted walk" in window.counters_label.text()
    by_cli = tmp_path / "cli.csv"
    assert cli(["process", str(walk), "--out", str(by_cli)]) == 0  # no flags at all
    assert _exported(window, qtbot, tmp_path / "app.csv") == by_cli.read_bytes()
    assert "pos_sd_e_m" in by_cli.read_text().splitlines()[0]

    # an explicit detector wins, in the window as on the command line
    window.zupt_preset_actions["hand"].trigger()
    qtbot.waitUntil(lambda: window.loaded.zupt_preset == "hand", timeout=60000)
    assert window.loaded.mounting is None and "automatic detector" not in window.banner_text()
    assert cli(["process", str(walk), "--out", str(by_cli), "--zupt-preset", "hand"]) == 0
    assert _exported(window, qtbot, tmp_path / "app-hand.csv") == by_cli.read_bytes()


def test_a_log_the_ins_does_not_suit_runs_the_attitude_pipeline_in_both_and_the_banner_says_so(
    make_window, qtbot, tmp_path
):
    from tests.support.recordings import simulated_log

    sim_log = simulated_log(tmp_path / "short.csv", "figure8", 1.5, seed=1)  # too short to classify
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=120000):
        window.replay.open_files([sim_log])
    mounting = window.loaded.mounting["mounting"]
    assert mounting["fallback"] and "the INS does not apply" in window.banner_text()
    assert (
        window.banner.kind == "warning" and "too short" in window.banner_text()
    )  # the classifier's warning
    assert "pos_sd_e_m" not in window.loaded.results.diagnostics  # no uncertainty to draw
    by_cli, smooth = tmp_path / "cli.csv", tmp_path / "smooth.csv"
    assert cli(["process", str(sim_log), "--out", str(by_cli)]) == 0
    assert cli(["process", str(sim_log), "--out", str(smooth), "--engine", "smooth"]) == 0
    app = _exported(window, qtbot, tmp_path / "app.csv")
    assert app == by_cli.read_bytes() == smooth.read_bytes()  # the smooth pipeline, as before auto


def test_live_the_classifier_takes_a_walk_for_one_and_the_causal_ins_runs_and_says_so(
    make_window, qtbot
):
    from imuscope.core.ins.live import LiveInsPipeline

    window = make_window(device_url="sim://?scenario=walk&seed=2&realtime=1")
    qtbot.waitUntil(lambda: window.mode == "live" and window.plot_buffer.count > 50, timeout=20000)
    assert (
        not isinstance(window.live_view.pipeline, LiveInsPipeline) or window.session.live_kind
    )  # not before it decided
    qtbot.waitUntil(lambda: window.session.live_kind == "foot-mounted walk", timeout=60000)
    text = window.banner_text()
    assert (
        "Automatic detector" in text
        and "foot-mounted walk" in text
        and "the INS runs from now on" in text
    )
    qtbot.waitUntil(lambda: isinstance(window.live_view.pipeline, LiveInsPipeline), timeout=5000)
    assert (
        window.live_view.pipeline.detector_spec == "foot"
    )  # causal: the threshold preset for a foot
    qtbot.waitUntil(
        lambda: window.scene.uncertainty.item.visible(), timeout=10000
    )  # the live σ drawn
    assert "ins (causal, automatic: foot-mounted walk)" in window.pipeline_label.text()


def test_where_the_ins_does_not_apply_the_attitude_engine_runs_with_the_parameters_set_for_it(
    make_window, qtbot, tmp_path
):
    from imuscope.core.session import backend
    from tests.support.recordings import simulated_log

    short = simulated_log(
        tmp_path / "short.csv", "figure8", 1.5, seed=2
    )  # too short: the smooth pipeline
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=120000):
        window.replay.open_files([short])
    before = window.loaded.results.quat.copy()
    window.tuning.set_engine_params({"smooth": {"tauAcc": 0.05}})
    qtbot.waitUntil(
        lambda: window.loaded.engine == "smooth:tauAcc=0.05", timeout=60000
    )  # processed again, said
    expected = backend.process_whole_block(
        window.loaded.block, "smooth:tauAcc=0.05", True, window.loaded.profile
    )
    assert (window.loaded.results.quat == expected.quat).all() and not (
        window.loaded.results.quat == before
    ).all()
