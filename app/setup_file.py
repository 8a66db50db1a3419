"""A setup file: the processing and plot choices of the app, to share or keep beside a study.

File → Export setup… writes the engine and its parameters, the zero-velocity updates and the
detector's thresholds, and the plots (those of one's own, the hidden ones) as one JSON object
marked ``"imuscope_setup": 1``; Import setup… (or dropping the file on the window) puts them in
force. Qt-free: reading checks every value as the settings file's are checked, and a file that
is not a setup says so with its name.
"""

from __future__ import annotations

import json
from pathlib import Path

from app.settings import Settings, coerce_setting
from core.errors import LogFormatError
from core.jsonio import load_json_file

SETUP_MARK = "imuscope_setup"
SETUP_VERSION = 1
SETUP_KEYS = ("engine", "engine_params", "zupt", "zupt_preset", "zupt_params", "custom_plots", "hidden_plots")


def setup_of(settings: Settings) -> dict:
    """The setup part of ``settings``, marked as a setup."""
    return {SETUP_MARK: SETUP_VERSION, **{key: getattr(settings, key) for key in SETUP_KEYS}}


def write_setup(settings: Settings, path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(setup_of(settings), indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return path


def is_setup(data) -> bool:
    return isinstance(data, dict) and SETUP_MARK in data


def read_setup(path) -> dict:
    """The setup's values (only the keys it holds, each of its setting's type); LogFormatError
    naming the file when it is not JSON or not a setup."""
    data = load_json_file(path)
    if not is_setup(data):
        raise LogFormatError(path, f"not an imuscope setup (no {SETUP_MARK!r} key)")
    defaults = Settings()
    return {key: coerce_setting(key, data[key], getattr(defaults, key)) for key in SETUP_KEYS if key in data}
