"""Reading a device profile / calibration dict the way the pipeline and the engines need it.

A profile is a plain dict (from ``imuscope.core.calibration.profiles``, a calibration JSON, or a log's header). The
keys understood here, all optional (None or {} means "no calibration"):

    compass:  {"offset_gauss": [3], "matrix": [[3]×3]}   corrected = matrix · (raw − offset)
    gyro_offsets_dps: [3]            (or gyro: {"offsets_dps": [3]})  subtracted from the gyro
    accelerometer: {"offset_g": [3], "gain": [3]}   corrected = (raw − offset_g) / gain
    gyro_drift_dps: [3]              constant residual drift, °/s, subtracted by the seed engine
                                     (imuscope.core.calibration.profiles' gyro_angle_drift_dps when no offsets are set)
    compass_latency_samples: int     (or compass_latency_ms, or latency: {latency_samples, latency_ms})
    data_interval_ms: float          the device's sample interval (for ms → samples)
    zupt: {"window_s", "acc_tolerance_g", "gyro_threshold_dps", "min_rest_s"}

Layouts of the calibration commands' JSON (``{"offsets_dps": …}``, ``{"offset_gauss": …,
"matrix": …}``, ``{"latency_samples": …}``) are accepted at top level too, so a CAL.json can be
passed as it is.
"""

from __future__ import annotations


import numpy as np

from imuscope.core.files.jsonio import json_object
from imuscope.core.samples import SampleBlock

DEFAULT_COMPASS_LATENCY_MS = 12.0
"""The report's measured compass delay (6 samples at 2 ms): the default when nothing is calibrated."""


def _as_dict(value) -> dict:
    """A profile given as a dict, JSON text or an object with ``to_dict()`` (imuscope.core.calibration.profiles.Profile)."""
    return json_object(value.to_dict() if hasattr(value, "to_dict") else value)


def normalize_profile(profile) -> dict:
    """Flatten the accepted layouts into one dict with the canonical keys (missing → absent)."""
    raw = _as_dict(profile)
    for nested in ("calibration", "profile"):
        if nested in raw:
            inner = normalize_profile(raw[nested])
            raw = {**inner, **{k: v for k, v in raw.items() if k != nested}}
    out: dict = {}
    compass = _as_dict(raw.get("compass"))
    if not compass and "matrix" in raw and "offset_gauss" in raw:
        compass = {"offset_gauss": raw["offset_gauss"], "matrix": raw["matrix"]}
    if compass.get("matrix") is not None or compass.get("offset_gauss") is not None:
        out["compass"] = {
            "offset_gauss": np.asarray(
                compass.get("offset_gauss", [0.0, 0.0, 0.0]), dtype=float
            ).reshape(3),
            "matrix": np.asarray(compass.get("matrix", np.eye(3)), dtype=float).reshape(3, 3),
        }
    acc = _as_dict(raw.get("accelerometer"))
    if not acc and "offset_g" in raw and "gain" in raw:  # the calibration command's JSON, as it is
        acc = {"offset_g": raw["offset_g"], "gain": raw["gain"]}
    if acc.get("offset_g") is not None and acc.get("gain") is not None:
        out["accelerometer"] = {
            "offset_g": np.asarray(acc["offset_g"], dtype=float).reshape(3),
            "gain": np.asarray(acc["gain"], dtype=float).reshape(3),
        }
    gyro = _as_dict(raw.get("gyro"))
    offsets = raw.get("gyro_offsets_dps", gyro.get("offsets_dps", raw.get("offsets_dps")))
    if offsets is not None:
        out["gyro_offsets_dps"] = np.asarray(offsets, dtype=float).reshape(3)
    drift = raw.get("gyro_drift_dps", gyro.get("drift_dps"))
    if drift is None and offsets is None:
        # imuscope.core.calibration.profiles stores the angle drift at rest measured without offsets; once offsets
        # are subtracted it is already removed, so it only stands in when there are none
        drift = raw.get("gyro_angle_drift_dps", gyro.get("angle_drift_dps"))
    if drift is not None:
        out["gyro_drift_dps"] = np.asarray(drift, dtype=float).reshape(3)
    latency = _as_dict(raw.get("latency"))
    for key in ("compass_latency_samples", "compass_latency_ms"):
        short = key.replace("compass_", "")
        value = raw.get(key, latency.get(short, raw.get(short)))
        if value is not None:
            out[key] = float(value)
    if raw.get("data_interval_ms") is not None:
        try:
            out["data_interval_ms"] = float(raw["data_interval_ms"])
        except (TypeError, ValueError):
            pass
    zupt = _as_dict(raw.get("zupt"))
    if zupt:
        out["zupt"] = zupt
    return out


def profile_from_header(header: dict, source=None) -> dict | None:
    """The calibration a log's header asks processing to apply (None: nothing to apply).

    ``profile`` (what the live pipeline applied while recording) and ``calibration`` entries,
    as dicts or JSON text (text that is not a JSON object is ignored), with the spacing of the
    log's samples as ``data_interval_ms`` (its ``sample_interval_ms`` when the header has one). What the 1056 driver records under ``calibration`` — ``host`` (corrections
    it applied on the host) and ``factory`` (conversion constants) — and the simulator's
    ``simulator`` entry (its error model) are layouts :func:`normalize_profile` does not read, so
    nothing already in the samples is applied twice. Used by ``process`` and by the app's replay,
    so both apply the same calibration to the same log. A value of the wrong type or out of its
    range (``imuscope.core.files.schema``) is a LogFormatError naming ``source`` (the log's path) and the key.
    """
    from imuscope.core.files.schema import check_file, header_profile_schema

    from imuscope.core.errors import LogFormatError
    from imuscope.core.files.jsonio import loads_strict

    where = source or "the log header"
    found = {}
    for key in ("profile", "calibration"):
        given = header.get(key)
        if isinstance(given, str) and given.lstrip().startswith(
            "{"
        ):  # meant as JSON, but not strict JSON
            try:
                loads_strict(given, where)
            except LogFormatError as exc:
                raise LogFormatError(where, f"header {key}: {exc.problem}") from None
        value = _as_dict(given)
        if value:
            # a damaged calibration is refused, naming the file and key, never applied
            check_file(header_profile_schema(), value, where, f"header {key}")
            found[key] = value
    if not found:
        return None
    # ms → samples needs the spacing of the samples in the file: a 1056 recording holds every raw
    # sample (sample_interval_ms) whatever data interval the user chose for the display
    for key in ("sample_interval_ms", "data_interval_ms"):
        if header.get(key) not in (None, ""):
            found["data_interval_ms"] = header[key]
            break
    return found


def compass_latency_samples(profile, sample_interval_s: float) -> int:
    """k for the report's latency pairing: calibrated samples, else ms / interval, else 12 ms."""
    p = normalize_profile(profile)
    if "compass_latency_samples" in p:
        return max(0, int(round(p["compass_latency_samples"])))
    latency_ms = p.get("compass_latency_ms", DEFAULT_COMPASS_LATENCY_MS)
    interval_ms = p.get("data_interval_ms", sample_interval_s * 1000.0)
    return max(0, int(round(latency_ms / max(interval_ms, 1e-9))))


def apply_profile(block: SampleBlock, profile) -> SampleBlock:
    """The block with the profile's gyro offsets, accelerometer and compass corrections applied (a copy)."""
    p = normalize_profile(profile)
    if not p.get("compass") and p.get("gyro_offsets_dps") is None and not p.get("accelerometer"):
        return block
    changes = {}
    if p.get("accelerometer"):
        acc = p["accelerometer"]
        changes["acc_g"] = (block.acc_g - acc["offset_g"]) / acc["gain"]
    if p.get("gyro_offsets_dps") is not None:
        changes["gyro_dps"] = block.gyro_dps - p["gyro_offsets_dps"]
    if p.get("compass"):
        c = p["compass"]
        changes["mag_gauss"] = (block.mag_gauss - c["offset_gauss"]) @ c["matrix"].T
    from dataclasses import replace

    return replace(block, **changes)
