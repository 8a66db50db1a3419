"""The desktop app's settings: typed, described, versioned, stored as JSON in the config folder.

The file is ``settings.json`` in :func:`imuscope.core.config.config_dir` (``IMUSCOPE_CONFIG_DIR`` moves it;
the tests always do). Unknown keys are ignored and missing ones take their defaults, so an older
or newer file never stops the app from starting; a file that is not JSON at all is set aside as
``settings.json.bad`` and the defaults are used.

Window geometry and dock layout are Qt's own opaque blobs (``QMainWindow.saveGeometry`` /
``saveState``), kept here as base64 text; this module itself never imports Qt.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from imuscope.core.config import config_dir
from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import loads_strict

SETTINGS_VERSION = 2  # 2: the ZUPT detector "auto" (the log classified) became the default
SETTINGS_FILE = "settings.json"
MAX_RECENT_FILES = 10


@dataclass
class Settings:
    """Everything the app remembers between starts (units in the names)."""

    version: int = SETTINGS_VERSION
    window_geometry_b64: str = ""  # QMainWindow.saveGeometry(), base64
    window_state_b64: str = ""  # QMainWindow.saveState(): docks and toolbars, base64
    plot_window_s: float = 10.0  # live plots show the last this-many seconds
    trail_s: float = 10.0  # the 3D trajectory's fading tail, seconds
    replay_tail: bool = False  # a replay draws the fading tail only, not its whole path
    engine: str = "default"  # orientation engine name (imuscope.core.fusion.ENGINES)
    engine_params: dict = field(
        default_factory=dict
    )  # engine name → {parameter: value} set in Engine parameters…
    zupt: bool = True  # zero-velocity updates on
    zupt_preset: str = "auto"  # stationary detector: "auto" (chosen for each log: imuscope.core.motion.auto_choice), "hand" (held, carried) or "foot" (mounted on a shoe)
    zupt_params: dict = field(
        default_factory=dict
    )  # preset → {threshold: value} set in Detector thresholds…
    follow_device: bool = True  # the 3D camera follows the board
    hidden_plots: list = field(
        default_factory=list
    )  # keys of the plots the user hid (imuscope.core.session.plot_table)
    custom_plots: list = field(
        default_factory=list
    )  # plots of one's own: [{"title": str, "columns": [str, …]}]
    xy_plots: list = field(
        default_factory=list
    )  # XY plot windows open: [{"x": column, "y": column, "equal": bool, "whole": bool}]
    show_values: bool = (
        True  # each plot reads out its values at the cursor (live: the newest sample)
    )
    data_interval_ms: float = 4.0  # requested device data interval
    last_device: str = ""  # device URL used last time
    recent_files: list = field(default_factory=list)  # most recent first, absolute paths
    record_dir: str = ""  # folder new recordings go to (empty: the home folder)
    new_file_after_replug: bool = (
        False  # a replugged device continues the recording (False) or starts name-2.csv
    )
    playback_speed: float = 1.0  # replay speed factor; 0 means as fast as possible
    loop_playback: bool = False
    timed_record_min: float = 10.0  # File → Record for a set time…: the last length chosen, minutes
    udp_target: str = (
        "127.0.0.1:9870"  # Device → Stream over UDP: where the JSON datagrams go (HOST:PORT)
    )
    shown_first_run_hint: bool = False

    def add_recent_file(self, path) -> None:
        """Put ``path`` at the top of the recent files (no duplicates, at most MAX_RECENT_FILES)."""
        path = str(Path(path).resolve())
        self.recent_files = [path] + [p for p in self.recent_files if p != path]
        del self.recent_files[MAX_RECENT_FILES:]

    def forget_recent_file(self, path) -> bool:
        """Drop ``path`` from the recent files (it is gone); True if it was listed."""
        path = str(Path(path).resolve())
        kept = [p for p in self.recent_files if p != path]
        forgotten = len(kept) != len(self.recent_files)
        self.recent_files = kept
        return forgotten


def settings_path() -> Path:
    return config_dir() / SETTINGS_FILE


def coerce_setting(name: str, value, default):
    """Value converted to the type of the default, or the default when it cannot be."""
    try:
        if isinstance(default, bool):
            return bool(value)
        if isinstance(default, int):
            return int(value)
        if isinstance(default, float):
            return float(value)
        if isinstance(default, str):
            return str(value)
        if name == "custom_plots":
            return [
                {"title": str(p["title"]), "columns": [str(c) for c in p["columns"]]}
                for p in value
                if isinstance(p, dict) and isinstance(p.get("columns"), list) and "title" in p
            ]
        if name == "xy_plots":
            return [
                {
                    "x": str(p["x"]),
                    "y": str(p["y"]),
                    "equal": bool(p.get("equal", True)),
                    "whole": bool(p.get("whole", False)),
                }
                for p in value
                if isinstance(p, dict) and "x" in p and "y" in p
            ]
        if isinstance(default, list):
            return [str(v) for v in value] if isinstance(value, list) else list(default)
        if isinstance(
            default, dict
        ):  # engine_params, zupt_params: {name: {parameter: number or bool}}; checked when used
            if not isinstance(value, dict):
                return dict(default)
            return {
                str(k): {str(p): v for p, v in inner.items() if isinstance(v, (bool, int, float))}
                for k, inner in value.items()
                if isinstance(inner, dict)
            }
    except (TypeError, ValueError):
        pass
    return default


def load_settings(path: Path | None = None) -> Settings:
    """The stored settings, or the defaults when there are none (never raises for a bad file)."""
    path = settings_path() if path is None else Path(path)
    defaults = Settings()
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return defaults
    except OSError:
        return defaults
    try:
        stored = loads_strict(text, path)
        if not isinstance(stored, dict):
            raise ValueError("settings are not a JSON object")
    except (ValueError, LogFormatError):
        # Keep the broken file for the user to look at, start fresh.
        try:
            os.replace(path, path.with_name(path.name + ".bad"))
        except OSError:
            pass
        return defaults
    values = {}
    for f in fields(Settings):
        default = getattr(defaults, f.name)
        if f.name in stored:
            values[f.name] = coerce_setting(f.name, stored[f.name], default)
    if stored.get("version") == 1 and values.get("zupt_preset") == "hand":
        # version 1 had no "auto" and wrote its default "hand" for everyone: the new default,
        # which is what a user who never chose gets (a chosen "foot" stays)
        values["zupt_preset"] = "auto"
    values["version"] = SETTINGS_VERSION  # migrated on load; older versions had a subset of keys
    return Settings(**values)


def save_settings(settings: Settings, path: Path | None = None) -> Path:
    """Write the settings atomically (temp file + rename) and return the path."""
    path = settings_path() if path is None else Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(json.dumps(asdict(settings), indent=2, sort_keys=True), encoding="utf-8")
    os.replace(temporary, path)
    return path
