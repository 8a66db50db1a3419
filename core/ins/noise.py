"""The INS filter's noise model: the sensor's own noise (device profile) plus unmodelled motion.

The process noise of a foot-mounted or hand-held INS is not the sensor's noise alone: heel
strikes, vibration, the coning and sculling a 200–300 Hz mechanisation misses and the
accelerometer's misalignment add far more. So each density the filter uses is

    density² = sensor white noise² (``imuscope noise``, or the 1056's figures) + motion noise² (a parameter)

Sensor figures come from the profile's ``noise`` entry, in the layout ``imuscope noise --json``
writes (``figures → gyro|acc → raw → x|y|z → white``: °/s/√Hz and g/√Hz; the axes' mean is
used); without it, the 1056 figures below stand in.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.ins.filter import FilterNoise
from imuscope.core.files.jsonio import json_object
from imuscope.core.samples import GRAVITY_MPS2

GYRO_WHITE_DPS_RTHZ_1056 = 0.0085
"""1056 gyro white noise, °/s/√Hz (0.095 °/s rms over its 125 Hz bandwidth at 4 ms)."""
ACC_WHITE_G_RTHZ_1056 = 2.5e-5
"""1056 accelerometer white noise, g/√Hz (0.28 mg rms over 125 Hz)."""
GYRO_BIAS_WALK_DPS_PER_S_RTHZ = 1e-3
"""Gyro bias random walk, °/s per √s: a MEMS gyro's bias wanders ~0.06 °/s in an hour."""
ACC_BIAS_WALK_G_PER_S_RTHZ = 1e-5
"""Accelerometer bias random walk, g per √s."""
INITIAL_GYRO_BIAS_SD_DPS = 0.5
"""Uncalibrated gyro bias, °/s (1056: up to ~1 °/s after warm-up; less with gyro offsets)."""
INITIAL_ACC_BIAS_SD_G = 0.01
INITIAL_TILT_SD_DEG = 1.0
"""The initial roll/pitch from the first rest's mean specific force (a 1 % accelerometer error)."""
INITIAL_VELOCITY_SD_MPS = 0.01
INITIAL_POSITION_SD_M = 1e-4
INITIAL_HEADING_SD_DEG = 0.01
"""The start defines north when there is no compass: its heading error is zero by definition."""


def sensor_white_noise(profile) -> tuple[float, float]:
    """(gyro °/s/√Hz, accelerometer g/√Hz) from the profile's ``noise`` entry, else the 1056's."""
    gyro, acc = GYRO_WHITE_DPS_RTHZ_1056, ACC_WHITE_G_RTHZ_1056
    raw = json_object(profile or {})
    noise = json_object(
        raw.get("noise") or json_object(raw.get("profile") or {}).get("noise") or {}
    )
    figures = json_object(noise.get("figures", noise))
    for sensor in ("gyro", "acc"):
        axes = json_object(json_object(figures.get(sensor) or {}).get("raw") or {})
        whites = [float(json_object(axes.get(axis) or {}).get("white", np.nan)) for axis in "xyz"]
        whites = [w for w in whites if np.isfinite(w) and w > 0]
        if whites:
            if sensor == "gyro":
                gyro = float(np.mean(whites))
            else:
                acc = float(np.mean(whites))
    return gyro, acc


def filter_noise(
    values: dict,
    profile=None,
    gyro_calibrated: bool = False,
    heading: bool = False,
    level: bool = False,
    stance_height: bool = False,
) -> FilterNoise:
    """The filter's :class:`FilterNoise` (SI) from the engine's parameter ``values`` and the
    profile's sensor noise; ``gyro_calibrated``: the profile subtracts gyro offsets (a tighter
    initial bias); ``heading``: the compass is used; ``stance_height``: the stance height update
    (a foot) is used."""
    gyro_white, acc_white = sensor_white_noise(profile)
    acc_noise = np.hypot(acc_white * GRAVITY_MPS2, values["acc_motion_noise_mps2_rthz"])
    gyro_noise = np.radians(np.hypot(gyro_white, values["gyro_motion_noise_dps_rthz"]))
    bias_sd = INITIAL_GYRO_BIAS_SD_DPS * (0.2 if gyro_calibrated else 1.0)
    heading_sd = (
        np.radians(values["initial_heading_sd_deg"])
        if heading
        else np.radians(INITIAL_HEADING_SD_DEG)
    )
    initial = (
        (INITIAL_POSITION_SD_M,) * 3
        + (INITIAL_VELOCITY_SD_MPS,) * 3
        + (np.radians(INITIAL_TILT_SD_DEG),) * 2
        + (heading_sd,)
        + (INITIAL_ACC_BIAS_SD_G * GRAVITY_MPS2,) * 3
        + (np.radians(bias_sd),) * 3
    )
    zero_rate = values["zero_rate_sd_dps"]
    return FilterNoise(
        acc_noise=float(acc_noise),
        gyro_noise=float(gyro_noise),
        acc_bias_walk=ACC_BIAS_WALK_G_PER_S_RTHZ * GRAVITY_MPS2,
        gyro_bias_walk=float(np.radians(GYRO_BIAS_WALK_DPS_PER_S_RTHZ)),
        zero_velocity_sd=values["zero_velocity_sd_mps"],
        zero_rate_sd=float(np.radians(zero_rate)) if zero_rate > 0 else float("inf"),
        heading_sd=float(np.radians(values["heading_sd_deg"])) if heading else float("inf"),
        initial_sd=tuple(float(x) for x in initial),
        level_sd=float(values.get("level_sd_mps2", 0.0))
        if level and values.get("level_sd_mps2", 0.0) > 0
        else float("inf"),
        stance_height_sd=(
            float(values["stance_height_sd_m"])
            if stance_height and values.get("stance_height_sd_m", 0.0) > 0
            else float("inf")
        ),
        stance_height_gate_m=float(values.get("stance_height_gate_m", 0.08)),
        dynamic_acc_noise=float(values.get("acc_dynamic_noise_rts", 0.0)),
        dynamic_gyro_noise=float(values.get("gyro_dynamic_noise_rts", 0.0)),
    )
