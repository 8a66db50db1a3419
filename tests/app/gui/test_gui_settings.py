"""The app's settings file and the replay clock, without Qt: typed, versioned, never the user's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.settings import (
    MAX_RECENT_FILES,
    SETTINGS_VERSION,
    Settings,
    load_settings,
    save_settings,
    settings_path,
)


def test_settings_live_in_the_test_config_folder_not_the_users(config_dir):
    assert settings_path().parent == config_dir


def test_settings_round_trip_with_types(tmp_path):
    settings = Settings(plot_window_s=30.0, engine="vqf", zupt=False, window_state_b64="AAEC")
    settings.add_recent_file(tmp_path / "a.csv")
    save_settings(settings)
    stored = json.loads(settings_path().read_text())
    assert stored["version"] == SETTINGS_VERSION
    again = load_settings()
    assert (again.plot_window_s, again.engine, again.zupt, again.window_state_b64) == (
        30.0,
        "vqf",
        False,
        "AAEC",
    )
    assert again.recent_files == [str((tmp_path / "a.csv").resolve())]


def test_unknown_keys_wrong_types_and_broken_files_fall_back_to_defaults():
    settings_path().write_text(
        json.dumps(
            {
                "version": 0,
                "plot_window_s": "not a number",
                "engine": "smooth",
                "from_the_future": 1,
            }
        )
    )
    loaded = load_settings()
    assert loaded.plot_window_s == Settings().plot_window_s
    assert loaded.engine == "smooth" and loaded.version == SETTINGS_VERSION
    settings_path().write_text("{ this is not json")
    assert load_settings() == Settings()
    assert settings_path().with_name("settings.json.bad").exists()  # kept for the user to look at


def test_recent_files_most_recent_first_without_repeats(tmp_path):
    settings = Settings()
    for i in range(MAX_RECENT_FILES + 3):
        settings.add_recent_file(tmp_path / f"{i}.csv")
    settings.add_recent_file(tmp_path / "5.csv")
    assert len(settings.recent_files) == MAX_RECENT_FILES
    assert settings.recent_files[0].endswith("5.csv")
    assert len(set(settings.recent_files)) == MAX_RECENT_FILES


def test_playback_clock_plays_steps_seeks_and_loops():
    pytest.importorskip("pyqtgraph")
    from imuscope.app.gui.transport import PlaybackClock

    clock = PlaybackClock()
    clock.load(np.arange(0.0, 10.0, 0.004))
    clock.playing, clock.speed = True, 2.0
    clock.advance(1.5)
    assert clock.position_s == pytest.approx(3.0)
    clock.step(1)
    assert not clock.playing and clock.position_s == pytest.approx(3.004)
    clock.seek(99.0)
    assert clock.position_s == pytest.approx(clock.stop_s)
    clock.seek(9.0)
    clock.playing, clock.loop, clock.speed = True, True, 1.0
    clock.advance(2.0)  # past the end → wraps to the start
    assert clock.playing and clock.position_s == pytest.approx(1.0 + 0.004, abs=0.01)


def test_rolling_columns_keep_the_newest_samples_in_order():
    pytest.importorskip("pyqtgraph")
    from imuscope.core.session.buffers import RollingColumns

    buffer = RollingColumns(5, ("a",))
    for start in range(0, 12, 3):
        t = np.arange(start, start + 3, dtype=float)
        buffer.append({"time_s": t, "a": 10 * t})
    np.testing.assert_array_equal(buffer.time(), [7, 8, 9, 10, 11])
    np.testing.assert_array_equal(buffer.column("a"), [70, 80, 90, 100, 110])
