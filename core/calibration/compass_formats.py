"""Export and import of a compass correction in every form users meet (all round-trip).

Our form: ``b = matrix · (m − offset_gauss)``, |b| = field_gauss. The others:

- Phidgets' 13 numbers (magField, offset0..2, gain0..2, T0..T5), applied by the driver as
  ``b = magField · M · (m − offset)`` with M = [[gain0, T0, T1], [T2, gain1, T3], [T4, T5, gain2]];
  the calibrator maps to a unit field, so M = matrix / field_gauss (gains ≈ 1/|B|) and
  magField = field_gauss. Values outside the library's ranges are refused
  (phidget1056-usb.md §3.4: magField 0.1…1000, offsets ±5, gains 0…15, T ±5).
- x-io Fusion: ``b = softIronMatrix · (m − hardIronOffset)`` (the current model, not the old
  ``S·m − h``).
- Magneto: ``b = A⁻¹ · (m − b₀)`` with the user's expected norm; A⁻¹ = matrix, b₀ = offset.
- Our JSON: the above plus provenance (serial, date, points used, metrics, local field).
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

import numpy as np

from imuscope.core.calibration.compass_correction import CompassCorrection
from imuscope.core.calibration.phidget13 import Phidget13Correction
from imuscope.core.errors import CalibrationError, LogFormatError
from imuscope.core.files.jsonio import dumps, load_json_file

# The vendor's 13-number form has one implementation, the driver's (it applies it on the host).
CALIBRATION_FORMAT = "imuscope compass calibration"
CALIBRATION_FORMAT_VERSION = 1


def to_phidget13(correction: CompassCorrection) -> dict:
    """The 13 numbers in the vendor's order (an ordered dict), range-checked."""
    correction.validate()
    return Phidget13Correction.from_matrix(
        correction.matrix, correction.offset_gauss, correction.field_gauss
    ).as_phidget13()


def from_phidget13(params) -> CompassCorrection:
    """From a dict with the 13 keys or a sequence of 13 numbers in the vendor's order."""
    phidget = Phidget13Correction.from_phidget13(params)
    correction = CompassCorrection(
        np.asarray(phidget.offset_gauss), phidget.matrix, phidget.mag_field
    )
    correction.validate()
    return correction


def phidget13_apply(params: dict, raw_gauss: np.ndarray) -> np.ndarray:
    """The driver's formula written out per axis (phidget1056-usb.md §3.4), for checking exports."""
    p = params
    x, y, z = (np.asarray(raw_gauss, dtype=float)[..., i] - p[f"offset{i}"] for i in range(3))
    return p["magField"] * np.stack(
        [
            p["gain0"] * x + p["T0"] * y + p["T1"] * z,
            p["T2"] * x + p["gain1"] * y + p["T3"] * z,
            p["T4"] * x + p["T5"] * y + p["gain2"] * z,
        ],
        axis=-1,
    )


def to_fusion(correction: CompassCorrection) -> dict:
    """x-io Fusion: softIronMatrix (3×3 rows) and hardIronOffset (3), same units as the readings."""
    correction.validate()
    return {
        "softIronMatrix": correction.matrix.tolist(),
        "hardIronOffset": correction.offset_gauss.tolist(),
    }


def from_fusion(data: dict, field_gauss: float | None = None) -> CompassCorrection:
    matrix = np.asarray(data["softIronMatrix"], dtype=float)
    offset = np.asarray(data["hardIronOffset"], dtype=float)
    if field_gauss is None:  # Fusion does not carry the field strength: take the matrix's scale
        field_gauss = float(np.cbrt(abs(np.linalg.det(matrix))))
    correction = CompassCorrection(offset, matrix, field_gauss)
    correction.validate()
    return correction


def to_magneto(correction: CompassCorrection) -> dict:
    """Magneto: combined bias b (3) and correction A⁻¹ (3×3) for the expected norm."""
    correction.validate()
    return {
        "b": correction.offset_gauss.tolist(),
        "A_inv": correction.matrix.tolist(),
        "norm": correction.field_gauss,
    }


def from_magneto(data: dict) -> CompassCorrection:
    correction = CompassCorrection(data["b"], data["A_inv"], data["norm"])
    correction.validate()
    return correction


def all_forms(correction: CompassCorrection) -> dict:
    return {
        "phidget13": to_phidget13(correction),
        "fusion": to_fusion(correction),
        "magneto": to_magneto(correction),
    }


def calibration_json(
    correction: CompassCorrection,
    metrics: dict | None = None,
    provenance: dict | None = None,
    extra: dict | None = None,
) -> dict:
    """Our calibration JSON: the interfaces.md keys, every export form and the provenance."""
    out = {"format": CALIBRATION_FORMAT, "format_version": CALIBRATION_FORMAT_VERSION}
    out.update(correction.as_dict())
    out.update(all_forms(correction))
    out["metrics"] = dict(metrics or {})
    prov = {"date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    prov.update(provenance or {})
    out["provenance"] = prov
    out.update(extra or {})
    return out


def save_calibration(path, data: dict) -> None:
    from imuscope.core.files.outputs import replace_when_complete

    text = dumps(data, indent=2) + "\n"
    replace_when_complete(Path(path), lambda partial: partial.write_text(text, encoding="utf-8"))


def load_calibration(path) -> CompassCorrection:
    """Read a compass correction from our JSON, or any file holding phidget13 / fusion / magneto forms.

    Parsed strictly (no NaN, no duplicated keys); anything unusable is a LogFormatError naming
    the file and the problem.
    """
    data = load_json_file(path)
    try:
        return correction_from_any(data)
    except (CalibrationError, ValueError, TypeError, KeyError, IndexError) as exc:
        raise LogFormatError(path, f"not a usable compass calibration: {exc}") from exc


CALIBRATION_MODELS = ("full", "hard-iron")


def calibration_model(data: dict) -> str:
    """Which model a calibration JSON holds: "full" (hard and soft iron fitted) or "hard-iron"
    (the offset fitted, the matrix kept from a profile or identity). Files written before the key
    existed were full calibrations and read as such."""
    model = data.get("model") if isinstance(data, dict) else None
    if model is None:
        return "full"
    if model not in CALIBRATION_MODELS:
        raise CalibrationError(f"model {model!r} is not one of {', '.join(CALIBRATION_MODELS)}")
    return model


def correction_from_any(data) -> CompassCorrection:
    """Our keys first, then phidget13, fusion (softIronMatrix/hardIronOffset), magneto (A_inv/b)."""
    if isinstance(data, (list, tuple)):
        return from_phidget13(data)
    if not isinstance(data, dict):
        raise CalibrationError("a compass calibration is a JSON object")
    if {"offset_gauss", "matrix", "field_gauss"} <= data.keys():
        calibration_model(data)  # a model this version does not know is not silently applied
        correction = CompassCorrection.from_dict(data)
        correction.validate()
        return correction
    if "phidget13" in data or "magField" in data:
        return from_phidget13(data.get("phidget13", data))
    if "softIronMatrix" in data or "fusion" in data:
        return from_fusion(data.get("fusion", data), data.get("field_gauss"))
    if "A_inv" in data or "magneto" in data:
        return from_magneto(data.get("magneto", data))
    raise CalibrationError(
        "no compass correction found (expected offset_gauss/matrix/field_gauss, "
        "phidget13, fusion or magneto keys)"
    )
