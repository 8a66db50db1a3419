"""The app's access to processing and log reading (Qt-free), with honest stand-ins.

The fusion pipeline (``imuscope.core.motion.pipeline``) and the log readers (``imuscope.core.logs``) are separate parts of
the project. When the pipeline is not importable the app still shows the raw sensors and a
*tilt-and-heading* attitude computed from one sample's accelerometer and compass (TRIAD): right
at rest, wrong in motion, no velocity or position. The status bar says which one is running.
"""

from __future__ import annotations

import os

import inspect
from typing import Callable

import numpy as np

from imuscope.core.frames import quat_from_matrix
from imuscope.core.logs.results import Results
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock


def engine_names() -> list[str]:
    """Engines the user can pick: "default" then ``imuscope.core.fusion.ENGINES`` (if installed)."""
    try:
        from imuscope.core.fusion import ENGINES
    except ImportError:
        return ["default"]
    return ["default"] + [name for name in ENGINES if name != "default"]


def _default_engines() -> tuple[str, str] | None:
    """(online, offline) engines "default" stands for; None without the fusion package."""
    try:
        from imuscope.core.fusion import DEFAULT_OFFLINE, DEFAULT_ONLINE
    except ImportError:
        return None
    return DEFAULT_ONLINE, DEFAULT_OFFLINE


LABEL_SETTINGS_CHARS = 24  # longer settings are counted, not spelled out, in a picker's text


def engine_label(engine: str, params_by_engine: dict | None = None) -> str:
    """The engine picker's text: "default" says which engines it stands for; an engine with
    parameters set says so, "vqf (tauMag=15)" or "vqf (3 parameters set)"."""
    defaults = _default_engines() if engine == "default" else None
    if defaults:
        live, logs = (_tuned_label(name, params_by_engine) for name in defaults)
        from imuscope.core.fusion.registry import DEFAULT_DEAD_RECKONING

        # on a log, the auto default runs the INS where it applies (imuscope.core.motion.auto_choice)
        return f"default ({live} live, {_tuned_label(DEFAULT_DEAD_RECKONING, params_by_engine)}/{logs} on logs)"
    return _tuned_label(engine, params_by_engine)


def _tuned_label(name: str, params_by_engine: dict | None) -> str:
    if not params_by_engine:
        return name
    try:
        from imuscope.core.params import split_spec
    except ImportError:
        return name
    settings = split_spec(resolved_engine_spec(name, params_by_engine, offline=True) or name)[1]
    if not settings:
        return name
    if len(settings) > LABEL_SETTINGS_CHARS:
        count = settings.count(",") + 1
        return f"{name} ({count} parameter{'s' if count > 1 else ''} set)"
    return f"{name} ({settings})"


def engine_in_use(engine: str, offline: bool) -> str:
    """For the status bar: the engine that runs, "tuned (default)" when the choice is "default"."""
    defaults = _default_engines() if engine == "default" else None
    return f"{defaults[1] if offline else defaults[0]} (default)" if defaults else engine


def engine_is_causal(engine: str) -> bool:
    """True when ``engine`` (a name or a spec) can run live (sample by sample); "default" always can."""
    try:
        from imuscope.core.fusion import ENGINES
        from imuscope.core.params import spec_name
    except ImportError:
        return True
    cls = ENGINES.get(spec_name(engine))
    return True if cls is None else bool(getattr(cls, "causal", True))


def engine_to_tune(choice: str, offline: bool) -> str | None:
    """The engine whose parameters apply to the window's engine ``choice``: "default" is the
    online or the offline default; an offline-only engine live is the online default. None
    without the fusion package or for an unknown name."""
    try:
        from imuscope.core.fusion import resolve_engine_name
    except ImportError:
        return None
    if not offline and not engine_is_causal(choice):
        choice = "default"  # what live processing runs instead (make_live_pipeline)
    try:
        return resolve_engine_name(choice, offline)
    except KeyError:
        return None


def usable_engine_values(name: str, params_by_engine: dict) -> dict:
    """The values set for engine ``name`` that still fit its parameters (imuscope.core.fusion.registry)."""
    from imuscope.core.fusion.registry import usable_engine_values as usable

    return usable(name, params_by_engine)


def resolved_engine_spec(choice: str, params_by_engine: dict, offline: bool) -> str | None:
    """The spec that runs for the engine ``choice``, "default" resolved ("smooth:tauMag=20",
    "smooth"); None without the fusion package or for an unknown name."""
    name = engine_to_tune(choice, offline)
    if name is None:
        return None
    from imuscope.core.fusion import engine_spec

    return engine_spec(name, usable_engine_values(name, params_by_engine))


def engine_spec_for(choice: str, params_by_engine: dict, offline: bool) -> str:
    """What the window runs for its engine ``choice`` with the parameters the user set
    (``params_by_engine``: engine name → {parameter: value}): "vqf:tauMag=15", or the choice
    itself when none is set (so "default" still reads "tuned (default)"). Values that no longer
    fit (a hand-edited settings file) are left out: the engine's defaults run."""
    spec = resolved_engine_spec(choice, params_by_engine, offline)
    return choice if spec is None or spec == engine_to_tune(choice, offline) else spec


def pipeline_available() -> bool:
    try:
        from imuscope.core.motion.pipeline import LivePipeline, process_block  # noqa: F401
    except ImportError:
        return False
    return True


def tilt_heading_results(block: SampleBlock) -> Results:
    """Attitude from each sample's gravity and field directions alone (the stand-in pipeline).

    Up (sensor frame) = accelerometer direction; North = the horizontal part of the field.
    Without a compass reading, heading is 0 (sensor x towards East as far as tilt allows).
    Velocity and position are left at zero: integrating without a filter would only show drift.
    """
    n = len(block)
    acc = np.asarray(block.acc_g, dtype=float)
    up = acc / np.linalg.norm(acc, axis=1, keepdims=True)
    mag = np.asarray(block.mag_gauss, dtype=float)
    # Hold the last valid compass reading over dropouts.
    if n:
        valid = block.mag_valid & np.all(np.isfinite(mag), axis=1)
        index = np.where(valid, np.arange(n), 0)
        np.maximum.accumulate(index, out=index)
        mag = np.where(valid.any(), mag[index], np.nan)
    east = np.cross(mag, up)
    fallback_east = np.cross(np.array([0.0, 1.0, 0.0]), up)
    bad = ~np.all(np.isfinite(east), axis=1) | (np.linalg.norm(np.nan_to_num(east), axis=1) < 1e-9)
    east = np.where(bad[:, None], fallback_east, east)
    east /= np.linalg.norm(east, axis=1, keepdims=True)
    north = np.cross(up, east)
    # Rows of R (sensor→world) are the world axes expressed in the sensor frame.
    matrix = np.stack([east, north, up], axis=1)
    quat = quat_from_matrix(matrix)
    finite = np.all(np.isfinite(quat), axis=1)
    quat[~finite] = (1.0, 0.0, 0.0, 0.0)
    world_acc = np.einsum("nij,nj->ni", matrix, np.nan_to_num(acc))
    lin_acc = (world_acc - np.array([0.0, 0.0, 1.0])) * GRAVITY_MPS2
    zeros = np.zeros((n, 3))
    gyro_norm = np.linalg.norm(np.nan_to_num(block.gyro_dps), axis=1)
    stationary = (gyro_norm < 2.0) & (
        np.abs(np.linalg.norm(np.nan_to_num(acc), axis=1) - 1.0) < 0.03
    )
    return Results(block.time_s.copy(), quat, lin_acc, zeros, zeros.copy(), stationary)


class TiltHeadingPipeline:
    """Stand-in for ``imuscope.core.motion.pipeline.LivePipeline`` with the same ``process(block)`` call."""

    name = "tilt+heading (no fusion pipeline installed)"

    def __init__(self, *args, **kwargs):
        pass

    def process(self, block: SampleBlock) -> Results:
        return tilt_heading_results(block)


def make_live_pipeline(
    engine: str,
    zupt: bool,
    profile=None,
    zupt_preset: str | None = None,
    interval_s: float | None = None,
    live_kind: str | None = None,
):
    """``imuscope.core.motion.pipeline.LivePipeline(engine, zupt, profile, interval_s)`` or the stand-in;
    ``zupt_preset`` ("hand"/"foot", imuscope.core.motion.zupt.ZUPT_PRESETS) overrides the profile's detector
    preset; ``interval_s`` is the interval between the samples it will get (the data interval).

    An engine that needs the whole recording (an offline smoother) runs live as "default";
    the window says so in its status bar. The INS runs live causally (imuscope.core.ins.live), with the
    threshold detector named, else the one that suits ``live_kind`` (what the live classifier
    took the stream for).
    """
    try:
        from imuscope.core.motion.pipeline import LivePipeline
    except ImportError:
        return TiltHeadingPipeline()
    if zupt and engine.partition(":")[0] == "ins":  # the INS, causal (imuscope.core.ins.live)
        from imuscope.core.ins.live import LiveInsPipeline, live_detector
        from imuscope.core.motion.zupt import ZUPT_PRESETS

        detector = (
            zupt_preset
            if zupt_preset and zupt_preset.partition(":")[0] in ZUPT_PRESETS
            else live_detector(live_kind)
        )
        return LiveInsPipeline(profile, detector=detector, interval_s=interval_s)
    return LivePipeline(
        engine if engine_is_causal(engine) else "default",
        zupt,
        zupt_profile(profile, zupt_preset),
        interval_s=interval_s,
    )


def zupt_profile(profile, zupt_preset: str | None):
    """``profile`` with the detector the app's ZUPT menu chose: "auto" (or None) leaves the
    profile as it is (its detector, if it names one, else the ``auto`` choice: imuscope.core.ins.auto);
    "hand" names the hand-held detector with the profile's own thresholds (the preset's unless
    tuned in the profile), "foot" puts the foot-mounted preset in their place; a spec's
    thresholds ("hand:window_s=0.2") go over either."""
    if zupt_preset in (None, "auto"):
        return profile
    from imuscope.core.calibration.apply import normalize_profile
    from imuscope.core.motion.zupt import parse_detector_spec, with_zupt_preset

    name, values = parse_detector_spec(zupt_preset)
    if name != "hand":
        return with_zupt_preset(profile, zupt_preset)
    changed = dict(profile or {})
    changed["zupt"] = {**normalize_profile(profile).get("zupt", {}), **values, "preset": "hand"}
    return changed


def detector_spec_for(preset: str, params_by_preset: dict) -> str:
    """The detector the window runs for its ZUPT ``preset`` with the thresholds the user set
    (imuscope.core.motion.zupt.detector_spec_for), or the preset itself for one it does not know."""
    try:
        from imuscope.core.motion.zupt import ZUPT_PRESETS, detector_spec_for as spec_for
    except ImportError:
        return preset
    return spec_for(preset, params_by_preset) if preset in ZUPT_PRESETS else preset


def log_engine(engine: str, profile=None, zupt_preset: str | None = None):
    """The engine ``engine`` (a spec) made for a loaded log with the detector ``zupt_preset``, to
    hand to :func:`process_whole_block` and ask afterwards what it chose (``mounting``); the spec
    itself without the fusion package."""
    try:
        from imuscope.core.fusion import get_engine
    except ImportError:
        return engine
    return get_engine(engine, profile=zupt_profile(profile, zupt_preset), offline=True)


def mounting(engine) -> dict | None:
    """What an engine that picks its detector (the INS's ``auto``) chose for the log it ran, or
    None (imuscope.core.motion.auto_choice.mounting_of)."""
    from imuscope.core.motion.auto_choice import mounting_of

    return None if isinstance(engine, str) else mounting_of(engine)


def process_whole_block(
    block: SampleBlock,
    engine,
    zupt: bool,
    profile=None,
    progress: Callable[[float], None] | None = None,
    zupt_preset: str | None = None,
) -> Results:
    """The offline (non-causal) pipeline on a whole log; ``progress(fraction)`` when supported;
    ``zupt_preset`` as in :func:`make_live_pipeline`; ``engine``: a spec or an engine made by
    :func:`log_engine`."""
    try:
        from imuscope.core.motion.pipeline import process_block
    except ImportError:
        return tilt_heading_results(block)
    kwargs = dict(
        engine=engine, offline=True, zupt=zupt, profile=zupt_profile(profile, zupt_preset)
    )
    if progress is not None and "progress" in inspect.signature(process_block).parameters:
        kwargs["progress"] = progress
    return process_block(block, **kwargs)


def profile_from_header(header: dict) -> dict | None:
    """The calibration a replay must apply, from a log header (None: nothing to apply); the same
    as ``imuscope process`` applies (imuscope.core.calibration.apply.profile_from_header)."""
    try:
        from imuscope.core.calibration.apply import profile_from_header as from_header
    except ImportError:
        return None
    return from_header(header)


def describe_profile(profile) -> str:
    """What a profile corrects, in a few words for the status bar ('' when nothing)."""
    if not profile:
        return ""
    try:
        from imuscope.core.calibration.apply import normalize_profile
    except ImportError:
        return ""
    from imuscope.core.motion.zupt import ZUPT_PRESETS, ZuptParams

    normal = normalize_profile(profile)
    names = [
        label
        for key, label in (
            ("compass", "compass"),
            ("gyro_offsets_dps", "gyro offsets"),
            ("gyro_drift_dps", "gyro drift"),
            ("compass_latency_samples", "compass delay"),
            ("compass_latency_ms", "compass delay"),
        )
        if key in normal
    ]
    # every recording's profile spells out the default (hand-held) thresholds: only others are news
    if "zupt" in normal and ZuptParams.from_profile(normal) != ZUPT_PRESETS["hand"]:
        names.append("ZUPT tuning")
    return ", ".join(dict.fromkeys(names))


def describe_host_calibration(header: dict) -> str:
    """What the recording device corrected on the host while recording, in a few words ('' when
    nothing): the log header's ``calibration.host`` (already in the samples, so not applied again)."""
    from imuscope.core.calibration.phidget13 import Phidget13Correction
    from imuscope.core.calibration.raw_readings import host_corrections
    from imuscope.core.errors import ImuscopeError

    host = host_corrections((header or {}).get("calibration"))
    names = []
    offsets = host.get("gyro_offsets_dps")
    if isinstance(offsets, (list, tuple)) and any(abs(float(v)) > 0.0 for v in offsets):
        names.append("gyro offsets")
    compass = host.get("compass_correction_phidget13")
    if compass:
        try:
            if not Phidget13Correction.from_phidget13(compass).is_identity():
                names.append("compass")
        except (ImuscopeError, ValueError, TypeError, KeyError):
            names.append("compass (unreadable)")
    return ", ".join(names)


def open_log(path, column_map: dict | None = None):
    """``imuscope.core.logs.open_log(path)``: a reader with ``.header``, ``.iter_blocks()`` and ``.warnings``;
    ``column_map``: a column map's JSON object (``imuscope.core.logs.column_map``) to read a CSV with."""
    from imuscope.core.logs import open_log as core_open_log

    if column_map is None:
        return core_open_log(path)
    from imuscope.core.logs.column_map import parse_column_map

    return core_open_log(
        path,
        column_map=parse_column_map(column_map, f"the column mapping of {os.path.basename(path)}"),
    )


def foot_preset_advice(block: SampleBlock, profile=None) -> str | None:
    """Why the foot-mounted ZUPT preset would suit this log better than the profile's (imuscope.core.motion.gait)."""
    try:
        from imuscope.core.motion.gait import advise_foot_preset
    except ImportError:
        return None
    return advise_foot_preset(block, profile)


def score_log_task(task: tuple) -> tuple[list | None, str | None]:
    """One listed log's scores, a task of :func:`imuscope.core.batch.run_batch` (the window's "Score the
    engines on every listed log…" and its tuning over them): ``task`` is (path, engine specs,
    zupt, detector preset, detectors). Read whole, its header's calibration applied, offline.
    (scores, None), or (None, what is wrong with the log)."""
    from imuscope.core.errors import LogFormatError
    from imuscope.core.analysis.scoring import score_engines

    path, specs, zupt, preset, detectors = task
    try:
        reader = open_log(path)
        block = reader.read_all()
        if len(block) < 2 or not (block.has_sensor("acc") and block.has_sensor("gyro")):
            raise LogFormatError(path, "needs gyroscope and accelerometer samples")
        profile = zupt_profile(
            profile_from_header(dict(getattr(reader, "header", {}) or {})), preset
        )
        return score_engines(
            block, list(specs), profile=profile, offline=True, zupt=zupt, detectors=list(detectors)
        ), None
    except LogFormatError as exc:
        return None, str(exc)
    except OSError as exc:
        return None, f"{path}: {exc.strerror or exc}"
