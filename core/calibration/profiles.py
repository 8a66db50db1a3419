"""Per-device profiles: one versioned JSON file per serial in ``imuscope.core.config.profiles_dir()``.

A profile holds what a device needs applied on attach and what the pipeline reads. Keys the
processing reads (``imuscope.core.calibration.apply``; all optional — None when not calibrated):

- ``compass``: ``{"offset_gauss": [3], "matrix": [[3]×3], "field_gauss": float}`` — the corrected
  field is ``matrix · (B_raw − offset_gauss)``, gauss; plus ``phidget13`` (the vendor's 13
  numbers), ``metrics`` and ``provenance`` (date, points used, local field source).
- ``accelerometer``: ``{"offset_g": [3], "gain": [3], "residual_mg", "orientations"}`` — the
  corrected reading is ``(raw − offset_g) / gain``, g (applied by processing; the 1056 has no
  host-side accelerometer correction).
- ``gyro_offsets_dps``: [3], subtract from the gyro readings, °/s; ``gyro_offsets_sigma_dps`` [3].
- ``gyro_drift_dps_per_s``: [3], rate of change of the gyro bias, °/s per s (line fit on a long
  still capture); ``gyro_angle_drift_dps``: [3], angle drift rate at rest without offsets, °/s
  (the report's 0.04–0.06 °/s; the seed engine's constant correction).
- ``compass_latency_samples`` (float, samples at ``compass_latency_interval_ms``),
  ``compass_latency_ms`` (float).
- ``zupt``: ``{"acc_tolerance_g", "gyro_threshold_dps", "window_s"}`` stationary-detector thresholds
  (the fields of :class:`imuscope.core.motion.zupt.ZuptParams`; its defaults when not set).

File: ``<profiles_dir>/<serial>.json`` with ``"profile_version": 1``. Older versions are migrated
on load (v0: the flat pre-release layout, see :func:`migrate_v0_to_v1`). A file that cannot be
read or understood is reported (``Profile.problems``, a log warning) and moved aside to
``<name>.damaged-<timestamp>`` — never silently replaced. Writes are atomic (temp file + rename).
"""

from __future__ import annotations

import copy
import datetime as _dt
import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

from imuscope.core.files.outputs import replace_when_complete
from imuscope.core.config import profiles_dir
from imuscope.core.errors import CalibrationError, ImuscopeError, LogFormatError
from imuscope.core.files.jsonio import dumps, loads_strict
from imuscope.core.files.schema import check, profile_schema
from imuscope.core.motion.zupt import ZuptParams

log = logging.getLogger(__name__)

PROFILE_VERSION = 1
DEFAULT_ZUPT = ZuptParams().to_dict()
CALIBRATION_KEYS = (
    "compass",
    "accelerometer",
    "gyro_offsets_dps",
    "gyro_offsets_sigma_dps",
    "gyro_drift_dps_per_s",
    "gyro_angle_drift_dps",
    "compass_latency_samples",
    "compass_latency_ms",
    "compass_latency_interval_ms",
)


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _safe_name(serial: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", str(serial) or "unknown")
    return name.lstrip(".") or "unknown"


@dataclass
class Profile:
    serial: str
    data: dict = field(default_factory=dict)
    path: Path | None = None
    problems: list = field(
        default_factory=list
    )  # what went wrong loading it (damaged file moved aside...)
    migrated_from: int | None = None

    def __post_init__(self):
        base = {
            "profile_version": PROFILE_VERSION,
            "serial": str(self.serial),
            "created": _now(),
            "updated": None,
            "zupt": dict(DEFAULT_ZUPT),
        }
        base.update({k: None for k in CALIBRATION_KEYS})
        base.update(self.data)
        base["zupt"] = {**DEFAULT_ZUPT, **(base.get("zupt") or {})}
        self.data = base

    def __getitem__(self, key):
        return self.data[key]

    def get(self, key, default=None):
        value = self.data.get(key, default)
        return default if value is None else value

    def __setitem__(self, key, value):
        self.data[key] = value

    # --- typed setters used by the calibration commands and wizards ---------------------
    def set_compass(self, calibration: dict) -> None:
        """Store a compass calibration (our JSON: offset_gauss, matrix, field_gauss, ...)."""
        from imuscope.core.calibration.compass_correction import CompassCorrection

        CompassCorrection.from_dict(calibration).validate()
        keep = (
            "offset_gauss",
            "matrix",
            "field_gauss",
            "phidget13",
            "metrics",
            "provenance",
            "stage",
            "model",
            "offset_sigma_gauss",
            "soft_iron_source",
        )
        self.data["compass"] = {k: copy.deepcopy(calibration[k]) for k in keep if k in calibration}

    def set_gyro(self, gyro: dict) -> None:
        """Store a gyro calibration (GyroCalibration.as_json()); drift only when it was measured."""
        self.data["gyro_offsets_dps"] = list(gyro["offsets_dps"])
        self.data["gyro_offsets_sigma_dps"] = gyro.get("offsets_sigma_dps")
        if gyro.get("drift_dps_per_s") is not None:
            self.data["gyro_drift_dps_per_s"] = list(gyro["drift_dps_per_s"])
            self.data["gyro_angle_drift_dps"] = gyro.get("angle_drift_dps")

    def set_accelerometer(self, calibration: dict) -> None:
        """Store an accelerometer calibration (AccelerometerCalibration.as_json(): offset_g, gain)."""
        gain = [float(v) for v in calibration["gain"]]
        if len(gain) != 3 or not all(0.5 < v < 2.0 for v in gain):
            raise CalibrationError(f"accelerometer gains {gain} are not three numbers near 1")
        self.data["accelerometer"] = {
            "offset_g": [float(v) for v in calibration["offset_g"]],
            "gain": gain,
            "residual_mg": calibration.get("residual_mg"),
            "orientations": len(calibration.get("orientations") or []),
        }

    def set_latency(self, latency: dict) -> None:
        self.data["compass_latency_samples"] = float(latency["latency_samples"])
        self.data["compass_latency_ms"] = float(latency["latency_ms"])
        self.data["compass_latency_interval_ms"] = latency.get("sample_interval_ms")

    def compass_correction(self):
        """The stored CompassCorrection, or None."""
        from imuscope.core.calibration.compass_correction import CompassCorrection

        return (
            CompassCorrection.from_dict(self.data["compass"]) if self.data.get("compass") else None
        )

    def phidget13(self) -> dict | None:
        if not self.data.get("compass"):
            return None
        if self.data["compass"].get("phidget13"):
            return dict(self.data["compass"]["phidget13"])
        from imuscope.core.calibration.compass_formats import to_phidget13

        return to_phidget13(self.compass_correction())

    def as_header(self, applied_on_device=()) -> dict:
        """The profile for a log header, in the layout processing reads (``imuscope.core.calibration.apply``).

        ``applied_on_device`` names what the device already corrected in its samples
        ("compass correction", "gyro offsets", as :func:`apply_to_device` returns): those are
        listed under ``applied_on_device`` instead, so ``process`` does not correct twice.
        """
        header = {
            "profile_version": PROFILE_VERSION,
            "serial": self.serial,
            "updated": self.data.get("updated"),
            "applied_on_device": list(applied_on_device),
        }
        compass = self.data.get("compass")
        if compass and "compass correction" not in applied_on_device:
            header["compass"] = {k: compass[k] for k in ("offset_gauss", "matrix", "field_gauss")}
        if "gyro offsets" not in applied_on_device:
            header["gyro_offsets_dps"] = self.data.get("gyro_offsets_dps")
        accelerometer = self.data.get("accelerometer")
        if accelerometer:  # no 1056 corrects its accelerometer itself: processing always applies it
            header["accelerometer"] = {k: accelerometer[k] for k in ("offset_g", "gain")}
        for key in (
            "gyro_drift_dps_per_s",
            "gyro_angle_drift_dps",
            "compass_latency_samples",
            "compass_latency_ms",
            "compass_latency_interval_ms",
        ):
            header[key] = self.data.get(key)
        header["zupt"] = dict(self.data["zupt"])
        return {k: v for k, v in header.items() if v is not None}

    def to_json(self) -> dict:
        return copy.deepcopy(self.data)


MAX_SERIAL_CHARS = 64  # a 1056's serial is 6 digits; a file name has room for 255 bytes


def profile_path(serial: str) -> Path:
    """The profile file of ``serial``; ImuscopeError for a serial no device has (too long)."""
    if len(str(serial)) > MAX_SERIAL_CHARS:
        raise ImuscopeError(
            f"serial {str(serial)[:20]!r}… is {len(str(serial))} characters long; "
            f"a device's serial has at most {MAX_SERIAL_CHARS}"
        )
    return profiles_dir() / f"{_safe_name(serial)}.json"


def migrate_v0_to_v1(old: dict) -> dict:
    """v0 (pre-release, no ``profile_version``): flat keys ``compass_offset``, ``compass_matrix``,
    ``compass_field``, ``gyro_offsets``, ``gyro_drift``, ``latency_ms``, ``latency_samples``,
    ``zupt_acc_g``, ``zupt_gyro_dps``, ``zupt_window_s``. → v1's nested layout."""
    new = {
        "profile_version": 1,
        "serial": str(old.get("serial", "")),
        "created": old.get("created"),
        "updated": old.get("updated"),
    }
    if old.get("compass_offset") is not None and old.get("compass_matrix") is not None:
        new["compass"] = {
            "offset_gauss": list(old["compass_offset"]),
            "matrix": [list(r) for r in old["compass_matrix"]],
            "field_gauss": float(old.get("compass_field") or 1.0),
            "provenance": {"migrated_from": "profile v0"},
        }
    if old.get("gyro_offsets") is not None:
        new["gyro_offsets_dps"] = list(old["gyro_offsets"])
    if old.get("gyro_drift") is not None:
        new["gyro_drift_dps_per_s"] = list(old["gyro_drift"])
    if old.get("latency_ms") is not None:
        new["compass_latency_ms"] = float(old["latency_ms"])
    if old.get("latency_samples") is not None:
        new["compass_latency_samples"] = float(old["latency_samples"])
    zupt = {
        k_new: old[k_old]
        for k_old, k_new in (
            ("zupt_acc_g", "acc_tolerance_g"),
            ("zupt_gyro_dps", "gyro_threshold_dps"),
            ("zupt_window_s", "window_s"),
        )
        if old.get(k_old) is not None
    }
    if zupt:
        new["zupt"] = zupt
    return new


MIGRATIONS = {0: migrate_v0_to_v1}  # version → function producing version + 1


def _migrate(data: dict) -> tuple[dict, int | None]:
    version = data.get("profile_version", 0)
    if not isinstance(version, int) or version < 0:
        raise ValueError(f"profile_version {version!r} is not a version number")
    if version > PROFILE_VERSION:
        raise ValueError(
            f"profile_version {version} is newer than this imuscope understands ({PROFILE_VERSION})"
        )
    start = version if version < PROFILE_VERSION else None
    while version < PROFILE_VERSION:
        data = MIGRATIONS[version](data)
        version = data["profile_version"]
    return data, start


def _set_aside(path: Path) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%dT%H%M%S")
    target = path.with_name(f"{path.name}.damaged-{stamp}")
    n = 1
    while target.exists():
        target = path.with_name(f"{path.name}.damaged-{stamp}-{n}")
        n += 1
    path.replace(target)
    return target


def load_profile(serial: str, strict: bool = False) -> Profile:
    """The device's profile (a fresh one when none is saved yet).

    A damaged file is moved aside and reported in ``Profile.problems`` (and the log); with
    strict=True a LogFormatError naming the file and problem is raised instead (after moving it).
    """
    path = profile_path(serial)
    if not path.exists():
        return Profile(str(serial), path=path)
    problem = None
    try:
        raw = loads_strict(path.read_text(encoding="utf-8"), path)
        if not isinstance(raw, dict):
            raise ValueError("the file is not a JSON object")
        data, migrated = _migrate(raw)
        check(profile_schema(), data)  # a value out of its range is damage: never applied
        profile = Profile(str(serial), data=data, path=path, migrated_from=migrated)
        if profile.data.get("compass"):
            profile.compass_correction().validate()
    except LogFormatError as exc:
        problem, line = exc.problem, exc.line
    except UnicodeDecodeError:
        problem, line = "not UTF-8 text", None
    except (ValueError, KeyError, TypeError, CalibrationError) as exc:
        problem, line = f"not a usable profile: {exc}", None
    except OSError as exc:
        raise LogFormatError(path, f"cannot read profile: {exc.strerror or exc}") from exc
    else:
        if migrated is not None:
            log.info("%s: migrated profile from version %s to %s", path, migrated, PROFILE_VERSION)
        return profile
    moved = _set_aside(path)
    error = LogFormatError(path, f"{problem}; moved aside to {moved.name}", line=line)
    log.warning("%s", error)
    if strict:
        raise error
    return Profile(str(serial), path=path, problems=[str(error)])


def save_profile(profile: Profile) -> Path:
    """Write atomically; returns the path. Migrated profiles are written in the current version."""
    path = profile.path or profile_path(profile.serial)
    profile.data["updated"] = _now()
    profile.data["profile_version"] = PROFILE_VERSION
    text = dumps(profile.data, indent=2) + "\n"
    replace_when_complete(path, lambda partial: partial.write_text(text, encoding="utf-8"))
    profile.path = path
    return path


def apply_to_device(profile: Profile, device, previously_applied=()) -> list[str]:
    """Apply what the device itself can hold: the compass correction and the gyro offsets (both
    host-side for the 1056, re-applied on every attach).

    Returns what was applied; devices that cannot take a correction (replays, the simulator) are
    skipped, and their samples are corrected by processing instead. ``previously_applied``: what
    an earlier call put on this device; what the profile no longer holds (a calibration forgotten)
    is taken off it again.
    """
    applied = []
    params = profile.phidget13()
    if params is not None and device.capabilities.compass_correction:
        device.set_compass_correction(params)
        applied.append("compass correction")
    offsets = profile.get("gyro_offsets_dps")
    if offsets is not None and device.capabilities.gyro_offsets:
        device.set_gyro_offsets(offsets)
        applied.append("gyro offsets")
    withdrawn = set(previously_applied) - set(applied)
    if "compass correction" in withdrawn:
        device.set_compass_correction(None)
    if "gyro offsets" in withdrawn:
        device.set_gyro_offsets([0.0, 0.0, 0.0])
    return applied
