"""The declared shape of every file imuscope reads: types and ranges, checked on read.

One table per file kind — a device profile, a calibration file, a setup, a log header's
profile, a markers file, a column map — built from the field specs of ``imuscope.core.files.schema_fields``
(:class:`Number`, :class:`Vector`, :class:`Matrix`, :class:`Text`, :class:`Record`, …, re-exported
here). :func:`check` walks a parsed JSON value against one and raises :class:`SchemaError` naming
the key (``accelerometer.gain[1]``), the value and what is allowed; :func:`check_file` turns that
into a LogFormatError naming the file.

The ranges are those the command line enforces where it takes the same value (the detector's
thresholds are ``imuscope.core.motion.zupt.DETECTOR_PARAMETERS``, the engines' parameters their declared
:class:`imuscope.core.params.Parameter` ranges), and elsewhere what a 1056 (or any IMU the
readers import) can physically give: a gyro offset beyond the gyroscope's range, an
accelerometer gain of 0, a latency of a minute are damage, not calibration.

Unknown keys are allowed (a newer version's, a tool's notes) except in a ``strict`` record (the
column map: a misspelt key there would silently read the wrong column); wrongly typed or
out-of-range known keys are not. ``None`` stands for "not calibrated" where a field is ``optional``.
"""

from __future__ import annotations

from dataclasses import dataclass

from imuscope.core.files.schema_fields import (
    Anything,
    Column,
    Columns,
    Flag,
    ListOf,
    MapOf,
    Matrix,
    Number,
    OneOf,
    Record,
    SchemaError,
    Text,
    Vector,
)

# re-exported: a caller checks a file kind's table and imports both from here
from imuscope.core.files.schema_fields import check as check, check_file as check_file

PHYSICAL_LIMITS = {"acc": 200.0, "gyro": 20000.0, "mag": 100.0}
"""Largest |reading| per axis any IMU the readers import can report: acc g, gyro °/s, mag G.
MEMS parts top out near ±16…200 g, ±2000…6000 °/s and ±16…50 G; the 1056 itself at ±8 g,
±2000 °/s and ±5.5 G. Beyond these a reading is damage (a corrupt cell, 1e308), treated as
missing: flagged invalid, bridged and counted, never integrated (``imuscope.core.logs.base``)."""


PHIDGET1056_LIMITS = {"acc": 8.0, "gyro": 500.0, "mag": 10.0}
"""What a 1056 can report (spec/phidget1056-usb.md §2.3: the libraries clamp at ±5.1 g, ±400.1 °/s
and ±4.1 G; its raw full scale is about ±7.5 g), with room for a host-side compass correction."""


def physical_limits(header: dict | None) -> dict:
    """The limits of the sensor a log's header names: a 1056's, else any IMU's."""
    device = str((header or {}).get("device", ""))
    return PHIDGET1056_LIMITS if "1056" in device else PHYSICAL_LIMITS


# --- the fields -----------------------------------------------------------------------------
def _numbers(minimum, maximum, unit, optional=True) -> Vector:
    return Vector(Number(minimum, maximum, unit), optional=optional)


GYRO_OFFSET = Number(
    -100.0, 100.0, "°/s"
)  # a 1056's bias is a few °/s; beyond 100 °/s nothing can be still
ACC_OFFSET = Number(-2.0, 2.0, "g")
ACC_GAIN = Number(0.5, 2.0)  # as Profile.set_accelerometer takes them: near 1
COMPASS_OFFSET = Number(-20.0, 20.0, "G")
COMPASS_MATRIX_ENTRY = Number(-100.0, 100.0)
FIELD_STRENGTH = Number(0.01, 10.0, "G")  # the Earth's field is 0.25–0.65 G
LATENCY_SAMPLES = Number(0.0, 1000.0, "samples")
LATENCY_MS = Number(0.0, 1000.0, "ms")
INTERVAL_MS = Number(0.1, 10000.0, "ms")


def _detector_fields() -> dict:
    from imuscope.core.motion.zupt import DETECTOR_PARAMETERS, ZUPT_PRESETS

    # a threshold given is a number: null is no threshold the detector could run with
    fields = {p.name: Number(p.minimum, p.maximum, p.unit) for p in DETECTOR_PARAMETERS}
    fields["preset"] = Text(20, tuple(ZUPT_PRESETS))
    fields["min_rest_s"] = Number(0.0, 60.0, "s")
    return fields


COMPASS = Record(
    {
        "offset_gauss": _numbers(-20.0, 20.0, "G"),
        "matrix": Matrix(COMPASS_MATRIX_ENTRY, optional=True),
        "field_gauss": Number(0.01, 10.0, "G", optional=True),
        "stage": Text(40, optional=True),
        "metrics": Anything(),
        "provenance": Anything(),
        "phidget13": Anything(),
    },
    optional=True,
)
ACCELEROMETER = Record(
    {
        "offset_g": _numbers(-2.0, 2.0, "g"),
        "gain": _numbers(0.5, 2.0, ""),
        "residual_mg": Number(0.0, 10000.0, "mg", optional=True),
        "orientations": Anything(),
    },
    optional=True,
)
GYRO = Record(
    {
        "offsets_dps": _numbers(-100.0, 100.0, "°/s"),
        "offsets_sigma_dps": _numbers(0.0, 100.0, "°/s"),
        "drift_dps_per_s": _numbers(-1.0, 1.0, "°/s per s"),
        "drift_dps": _numbers(-100.0, 100.0, "°/s"),
        "angle_drift_dps": _numbers(-100.0, 100.0, "°/s"),
    },
    optional=True,
)
LATENCY = Record(
    {
        "latency_samples": Number(0.0, 1000.0, "samples", optional=True),
        "latency_ms": Number(0.0, 1000.0, "ms", optional=True),
        "sample_interval_ms": Number(0.1, 10000.0, "ms", optional=True),
    },
    optional=True,
)


def _calibration_fields() -> dict:
    """Every key a profile, a calibration file or a log header's profile may hold that
    processing reads (``imuscope.core.calibration.apply``, ``imuscope.core.calibration.profiles``), in every layout they come in."""
    return {
        "compass": COMPASS,
        "accelerometer": ACCELEROMETER,
        "gyro": GYRO,
        "latency": LATENCY,
        "gyro_offsets_dps": _numbers(-100.0, 100.0, "°/s"),
        "gyro_offsets_sigma_dps": _numbers(0.0, 100.0, "°/s"),
        "gyro_drift_dps_per_s": _numbers(-1.0, 1.0, "°/s per s"),
        "gyro_drift_dps": _numbers(-100.0, 100.0, "°/s"),
        "gyro_angle_drift_dps": _numbers(-100.0, 100.0, "°/s"),
        "compass_latency_samples": Number(0.0, 1000.0, "samples", optional=True),
        "compass_latency_ms": Number(0.0, 1000.0, "ms", optional=True),
        "compass_latency_interval_ms": Number(0.1, 10000.0, "ms", optional=True),
        "data_interval_ms": Number(0.1, 10000.0, "ms", optional=True),
        "zupt": Record(_detector_fields(), optional=True),
        # the calibration commands' JSON, read at the top level as it is
        **{
            name: spec
            for name, spec in {**GYRO.fields, **LATENCY.fields, **ACCELEROMETER.fields}.items()
        },
        "offset_gauss": _numbers(-20.0, 20.0, "G"),
        "matrix": Matrix(COMPASS_MATRIX_ENTRY, optional=True),
        "field_gauss": Number(0.01, 10.0, "G", optional=True),
    }


def calibration_schema() -> Record:
    """A calibration file, or one level of a log header's ``profile``/``calibration``."""
    return Record(_calibration_fields())


def profile_schema() -> Record:
    """A device profile file (``imuscope.core.calibration.profiles``, v1 after migration)."""
    return Record(
        {
            **_calibration_fields(),
            "profile_version": Number(0, 1000, integer=True, optional=True),
            "serial": Text(200, optional=True),
            "created": Text(100, optional=True),
            "updated": Text(100, optional=True),
        }
    )


def header_profile_schema() -> Record:
    """A log header's ``profile`` or ``calibration``: a calibration, possibly nested one level
    (``{"profile": {…}}``); the 1056 driver's ``host``/``factory`` and the simulator's entries
    are not read by processing and not checked here."""
    inner = calibration_schema()
    return Record(
        {
            **inner.fields,
            "profile": Record(inner.fields, optional=True),
            "calibration": Record(inner.fields, optional=True),
            "applied_on_device": ListOf(Text(100), 20, optional=True),
        }
    )


def setup_schema() -> Record:
    """A setup file (``imuscope.app.setup_file``): the engines' parameters in their declared ranges, the
    detector's thresholds in the command line's."""
    from imuscope.core.fusion import ENGINES
    from imuscope.core.motion.zupt import ZUPT_PRESETS, detector_parameters

    def engine_parameters(name):
        if name not in ENGINES:
            return None
        return MapOf(lambda p, n=name: _parameter_spec(ENGINES[n].parameters, p), "parameter")

    def preset_thresholds(name):
        if name not in ZUPT_PRESETS:
            return None
        return MapOf(lambda p, n=name: _parameter_spec(detector_parameters(n), p), "threshold")

    # no null: what the app writes always has a value, and a null would read as "off" or a default
    return Record(
        {
            "imuscope_setup": Number(1, 1000, integer=True),
            "engine": Text(200),
            "engine_params": MapOf(engine_parameters, "engine"),
            "zupt": Flag(),
            "zupt_preset": Text(20, ("auto", *ZUPT_PRESETS)),
            "zupt_params": MapOf(preset_thresholds, "detector preset"),
            "custom_plots": ListOf(
                Record(
                    {"title": Text(200), "columns": ListOf(Text(200), 100)},
                    required=("title", "columns"),
                ),
                100,
            ),
            "hidden_plots": ListOf(Text(200), 1000),
            "xy_plots": ListOf(
                Record(
                    {
                        "x": Text(200),
                        "y": Text(200),
                        "equal": Flag(optional=True),
                        "whole": Flag(optional=True),
                    },
                    required=("x", "y"),
                ),
                100,
            ),
        },
        required=("imuscope_setup",),
    )


@dataclass(frozen=True)
class _ParameterField:
    """A declared engine or detector Parameter as a field: its kind and range."""

    parameter: object
    optional: bool = False

    def check(self, value, key: str):
        try:
            return self.parameter.check(value)
        except ValueError as exc:
            raise SchemaError(key, str(exc)) from None


def _parameter_spec(parameters, name):
    found = next((p for p in parameters if p.name == name), None)
    return None if found is None else _ParameterField(found)


MARKER_ENTRY = Record(
    {
        "number": Number(1, 10**9, integer=True),
        "time_s": Number(unit="s"),
        "note": Text(10000, optional=True),
    },
    required=("number", "time_s"),
)
MARKERS = Record(
    {
        "imuscope_markers": Number(1, 1, integer=True),
        "log": Text(4096, optional=True),
        "markers": ListOf(MARKER_ENTRY, 100000, optional=True),
        "removed": ListOf(Number(1, 10**9, integer=True), 100000, optional=True),
    },
    required=("imuscope_markers",),
)
"""A markers file beside a log (``imuscope.core.logs.markers``)."""


def column_map_schema() -> Record:
    """A column map (``imuscope.core.logs.column_map``, ``--map MAP.json``, the window's import dialog):
    strict, every key known. What one key implies for another (``rate_hz`` instead of a time
    column) is the reader's to check."""
    from imuscope.core.logs.column_map import FORMAT_NAME, POS_UNITS, SENSOR_UNITS, TIME_UNITS

    def sensor(name: str) -> Record:
        return Record(
            {
                "columns": Columns(3),
                "unit": Text(20, tuple(SENSOR_UNITS[name])),
                "signs": Vector(OneOf((1, -1)), 3),
            },
            required=("columns", "unit"),
            strict=True,
        )

    return Record(
        {
            "format": Text(100, (FORMAT_NAME,)),
            "version": OneOf((1,)),
            "delimiter": Text(1, (",", ";", "\t", " "), optional=True),
            "header_rows": Number(0, 20, integer=True),
            "comment": Text(20),
            "time": Record(
                {
                    "column": Column(),
                    "unit": Text(20, tuple(TIME_UNITS)),
                    "rate_hz": Number(0.01, 1e5, "Hz"),
                },
                strict=True,
            ),
            "gyro": sensor("gyro"),
            "acc": sensor("acc"),
            "mag": sensor("mag"),
            "reference": Record(
                {
                    "quat": Columns(4),
                    "pos": Columns(3),
                    "pos_unit": Text(20, tuple(POS_UNITS)),
                    "frame": Text(20, ("other", "enu")),
                },
                required=("quat",),
                strict=True,
            ),
        },
        required=("format", "version", "time", "gyro"),
        strict=True,
    )
