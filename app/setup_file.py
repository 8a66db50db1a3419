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

from imuscope.app.settings import Settings, coerce_setting
from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import load_json_file

SETUP_MARK = "imuscope_setup"
SETUP_VERSION = 1
SETUP_KEYS = (
    "engine",
    "engine_params",
    "zupt",
    "zupt_preset",
    "zupt_params",
    "custom_plots",
    "hidden_plots",
    "xy_plots",
)


def setup_of(settings: Settings) -> dict:
    """The setup part of ``settings``, marked as a setup."""
    return {SETUP_MARK: SETUP_VERSION, **{key: getattr(settings, key) for key in SETUP_KEYS}}


def write_setup(settings: Settings, path) -> Path:
    from imuscope.core.files.outputs import replace_when_complete

    path = Path(path)
    text = json.dumps(setup_of(settings), indent=2, sort_keys=True) + "\n"
    replace_when_complete(path, lambda partial: partial.write_text(text, encoding="utf-8"))
    return path


def is_setup(data) -> bool:
    return isinstance(data, dict) and SETUP_MARK in data


def read_setup(path) -> dict:
    """The setup's values (only the keys it holds, each of its setting's type); LogFormatError
    naming the file when it is not JSON or not a setup."""
    from imuscope.core.files.schema import check_file, setup_schema

    data = load_json_file(path)
    if not is_setup(data):
        raise LogFormatError(path, f"not an imuscope setup (no {SETUP_MARK!r} key)")
    check_file(
        setup_schema(), data, path
    )  # a value out of range is refused, never dropped for a default
    defaults = Settings()
    return {
        key: coerce_setting(key, data[key], getattr(defaults, key))
        for key in SETUP_KEYS
        if key in data
    }


def apply_setup_to_arguments(args, setup: dict, offline: bool) -> None:
    """A command's ``--setup``: what the command line leaves unsaid comes from the setup. The
    engine (``--engine``, or each of ``--engines``) gets the setup's parameters for it, under
    the ones the command line sets; the setup's engine when none is named; its detector preset and
    thresholds when ``--zupt-preset`` is not given; no ZUPT when the setup switched it off."""
    from imuscope.core.motion.auto_choice import runs_dead_reckoning
    from imuscope.core.fusion import ENGINES, engine_spec, parse_engine_spec
    from imuscope.core.fusion.registry import DEFAULT_DEAD_RECKONING
    from imuscope.core.fusion.registry import split_spec_list, usable_engine_values
    from imuscope.core.motion.zupt import ZUPT_PRESETS, detector_spec_for

    params = setup.get("engine_params", {})

    def with_parameters(spec: str) -> str:
        name, given = parse_engine_spec(spec, offline)
        return engine_spec(name, {**usable_engine_values(name, params), **given})

    if hasattr(args, "engines"):  # score: every engine scored with the setup's parameters for it
        names = list(ENGINES) if args.engines in (None, "all") else split_spec_list(args.engines)
        args.engines = ",".join(with_parameters(spec) for spec in names)
    elif getattr(args, "engine", None) or setup.get("engine"):
        engine = args.engine or setup["engine"]
        if not args.engine and runs_dead_reckoning(
            engine, setup.get("zupt_preset"), setup.get("zupt", True), offline
        ):
            engine = DEFAULT_DEAD_RECKONING  # the window's auto default on a log (imuscope.core.motion.auto_choice)
        args.engine = with_parameters(engine)  # "default" resolves online or offline
    preset = setup.get("zupt_preset")
    if getattr(args, "zupt_preset", None) is None and preset in ZUPT_PRESETS:
        args.zupt_preset = detector_spec_for(preset, setup.get("zupt_params"))
    if setup.get("zupt") is False and hasattr(args, "no_zupt"):
        args.no_zupt = True
