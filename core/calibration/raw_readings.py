"""Back to what the sensor measured: undo the host-side corrections a 1056 stream already carries.

A 1056 stores nothing, so the driver (and the simulator, which plays one) corrects every sample
on the host: gyro − offsets, and the vendor's 13-number compass correction on valid compass
samples (``imuscope.core.devices.host_corrections``). What was in force is recorded as
``calibration.host`` — in ``DeviceInfo.calibration`` live and in every log header. Processing
leaves it alone (it is already in the samples), but a *calibration* must be measured on the raw
readings: fitting the corrected field, or averaging the corrected rate, would give a correction
relative to the old one, and saving that as the new absolute one would undo the old one on the
next attach.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from imuscope.core.calibration.phidget13 import Phidget13Correction
from imuscope.core.files.jsonio import json_object
from imuscope.core.samples import SampleBlock


def host_corrections(calibration) -> dict:
    """The ``host`` entry of a device's or a log header's ``calibration`` (a dict or its JSON
    text, as a CSV v1 header holds it); {} when there is none."""
    return json_object(json_object(calibration).get("host"))


def undo_host_corrections(block: SampleBlock, host: dict | None) -> SampleBlock:
    """``block`` as measured before the host corrections ``host`` (``{"gyro_offsets_dps": [3],
    "compass_correction_phidget13": {13 numbers}}``, either may be missing) were applied: gyro
    + offsets (°/s), compass through the inverse correction (gauss) on the rows it was applied
    to (finite and valid). Returns ``block`` itself when there is nothing to undo."""
    if not host or not len(block):
        return block
    changes = {}
    offsets = host.get("gyro_offsets_dps")
    if offsets is not None and np.any(np.asarray(offsets, dtype=float) != 0.0):
        changes["gyro_dps"] = block.gyro_dps + np.asarray(offsets, dtype=float).reshape(3)
    params = host.get("compass_correction_phidget13")
    if params:
        correction = Phidget13Correction.from_phidget13(params)
        if not correction.is_identity:
            mag = block.mag_gauss
            corrected = np.all(np.isfinite(mag), axis=1) & np.asarray(block.mag_valid, dtype=bool)
            measured = mag @ np.linalg.inv(correction.matrix).T + np.asarray(
                correction.offset_gauss
            )
            changes["mag_gauss"] = np.where(corrected[:, None], measured, mag)
    return replace(block, **changes) if changes else block
