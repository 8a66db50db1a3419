"""Managing a device's profile by hand: what it holds, a calibration file put into it, one
calibration taken out. What ``imuscope profile`` and the window's Device → Profile… do.

A calibration file is any that ``imuscope calibrate --out`` writes (compass, accelerometer, gyro,
latency) or another tool's compass correction (the vendor's 13 numbers, x-io Fusion's,
Magneto's: see ``imuscope.core.calibration.compass_formats``). A result the calibration itself refused is not taken.
"""

from __future__ import annotations

from pathlib import Path

from imuscope.core.errors import CalibrationError, LogFormatError
from imuscope.core.files.jsonio import load_json_file
from imuscope.core.calibration.profiles import Profile
from imuscope.core.files.schema import calibration_schema, check_file

KINDS = {
    "compass": ("compass",),
    "accelerometer": ("accelerometer",),
    "gyro": (
        "gyro_offsets_dps",
        "gyro_offsets_sigma_dps",
        "gyro_drift_dps_per_s",
        "gyro_angle_drift_dps",
    ),
    "latency": ("compass_latency_samples", "compass_latency_ms", "compass_latency_interval_ms"),
}
"""A calibration kind → the profile keys that hold it."""


def forget_calibration(profile: Profile, kind: str) -> bool:
    """Take the ``kind`` calibration out of the profile; False when it held none."""
    if kind not in KINDS:
        raise ValueError(f"unknown calibration {kind!r}; one of: {', '.join(KINDS)}")
    held = any(profile.data.get(key) is not None for key in KINDS[kind])
    for key in KINDS[kind]:
        profile.data[key] = None
    return held


def import_calibration(profile: Profile, path) -> str:
    """Put the calibration in the file at ``path`` into ``profile``; returns its kind. A file that
    holds none, or one its calibration refused, is a LogFormatError naming the file."""
    data = load_json_file(path)
    if isinstance(data, dict):
        check_file(calibration_schema(), data, path)  # types and ranges before anything is taken
    name = Path(path).name
    if isinstance(data, dict) and data.get("accepted") is False:
        raise LogFormatError(
            path,
            f"this calibration was refused ({data.get('reason') or 'no reason given'}): "
            "not imported",
        )
    try:
        if isinstance(data, dict) and "offsets_dps" in data:
            profile.set_gyro(data)
            return "gyro"
        if isinstance(data, dict) and "latency_samples" in data:
            profile.set_latency(data)
            return "latency"
        if isinstance(data, dict) and "offset_g" in data and "gain" in data:
            profile.set_accelerometer(data)
            return "accelerometer"
        profile.set_compass(_compass_entry(data, name))
        return "compass"
    except (CalibrationError, ValueError, TypeError, KeyError, IndexError) as exc:
        raise LogFormatError(path, f"not a calibration imuscope can use: {exc}") from exc


def _compass_entry(data, name: str) -> dict:
    """Our compass JSON as it is; another tool's correction in our layout, saying where it came from."""
    from imuscope.core.calibration.compass_formats import correction_from_any

    correction = correction_from_any(data)
    if isinstance(data, dict) and {"offset_gauss", "matrix", "field_gauss"} <= data.keys():
        return data
    return {**correction.as_dict(), "provenance": {"imported_from": name}}


def profile_facts(profile: Profile) -> dict:
    """What the profile holds, for people (JSON types; "not calibrated" where nothing is)."""
    data = profile.data
    compass = data.get("compass")
    if compass:
        metrics = compass.get("metrics") or {}
        provenance = compass.get("provenance") or {}
        compass_facts = {
            "model": compass.get("stage", "given"),
            "field_gauss": compass.get("field_gauss"),
            "offset_gauss": compass.get("offset_gauss"),
            "matrix": compass.get("matrix"),
            **({"fit": metrics} if metrics else {}),
            **({"from": provenance} if provenance else {}),
        }
    else:
        compass_facts = "not calibrated"
    accelerometer = data.get("accelerometer") or "not calibrated"
    gyro = (
        {
            "offsets_dps": data.get("gyro_offsets_dps"),
            "offsets_sigma_dps": data.get("gyro_offsets_sigma_dps"),
            "drift_dps_per_s": data.get("gyro_drift_dps_per_s"),
            "angle_drift_dps": data.get("gyro_angle_drift_dps"),
        }
        if data.get("gyro_offsets_dps") is not None
        else "not calibrated"
    )
    latency = (
        {
            "samples": data.get("compass_latency_samples"),
            "ms": data.get("compass_latency_ms"),
            "at interval_ms": data.get("compass_latency_interval_ms"),
        }
        if data.get("compass_latency_samples") is not None
        else "not calibrated (the device's default)"
    )
    return {
        "serial": profile.serial,
        "file": str(profile.path) if profile.path else None,
        "saved": data.get("updated") or "never",
        "compass": compass_facts,
        "accelerometer": accelerometer,
        "gyro": gyro,
        "compass latency": latency,
        "stationary detector": dict(data.get("zupt") or {}),
        **({"problems": list(profile.problems)} if profile.problems else {}),
    }
