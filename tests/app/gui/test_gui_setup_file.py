"""File → Export setup… / Import setup…: the engine, its parameters, the detector and the plots
travel in one file and are put in force on another machine (another settings folder)."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")


def test_a_setup_exported_here_is_in_force_there(replay, sim_log, qtbot, tmp_path, monkeypatch):
    window = replay(sim_log)
    window.scores.use_engine("vqf")
    window.tuning.set_engine_params({"vqf": {"tauMag": 15.0}})
    window.tuning.set_zupt_params({"foot": {"gyro_threshold_dps": 40.0}})
    window.set_zupt_preset("foot")
    window.plot_choice.add_custom_plot("Yaw and its rate", ["yaw_deg", "gyro_dps_z"])
    window.plot_choice.show_plots([key for key in window.plots.wanted_keys if key != "quat"])
    path = window.tuning.export_setup(str(tmp_path / "study.json"))
    written = json.loads(path.read_text())
    assert written["imuscope_setup"] == 1 and written["engine"] == "vqf"
    assert (
        written["engine_params"] == {"vqf": {"tauMag": 15.0}} and "quat" in written["hidden_plots"]
    )
    window.close()

    monkeypatch.setenv("IMUSCOPE_CONFIG_DIR", str(tmp_path / "another-machine"))
    other = replay(sim_log)
    assert other.settings.engine == "default" and not other.settings.custom_plots
    other.open_paths([str(path)])  # dropped on the window
    qtbot.waitUntil(
        lambda: (
            other.loaded.engine == "vqf:tauMag=15"
            and other.loaded.zupt_preset == "foot:gyro_threshold_dps=40"
        ),
        timeout=60000,
    )
    assert other.engine_box.currentData() == "vqf" and other.zupt_preset_actions["foot"].isChecked()
    assert (
        "custom:Yaw and its rate" in other.plots.shown_keys and "quat" not in other.plots.shown_keys
    )


def test_a_file_that_is_not_a_setup_changes_nothing(replay, sim_log, tmp_path):
    window = replay(sim_log)
    bad = tmp_path / "broken.json"
    bad.write_text('{"imuscope_setup": 1, "engine": ')
    assert not window.tuning.import_setup(str(bad))
    assert f"Not imported: {bad}" in window.banner.text()
    other = tmp_path / "other.json"
    other.write_text('{"engine": "vqf"}')
    assert not window.tuning.import_setup(str(other))
    assert "not an imuscope setup" in window.banner.text() and window.settings.engine == "default"
