"""Turns a sample block and its results into the flat columns the plots draw (Qt-free).

One call per display frame on the newly arrived samples; every column is (N,) float, NaN where
there is no value (a compass dropout, a sensor group missing from the log).
"""

from __future__ import annotations

import numpy as np

from imuscope.core.frames import compass_yaw_deg, quat_to_euler_deg
from imuscope.core.logs.results import Results
from imuscope.core.samples import SampleBlock
from imuscope.core.analysis.truth import aligned_reference_position, attitude_errors_deg
from imuscope.core.motion.zupt import ZuptParams, detector_ratios

DETECTOR_CLIP = 3.0
"""The stationary-detector plot shows its statistics up to this many times their threshold: the
interesting part is near 1, and motion reaches hundreds."""

# Names the pipeline may use for the corrected compass field and the disturbance flag.
_CORRECTED_MAG_KEYS = ("mag_corrected_gauss", "mag_gauss_corrected", "mag_calibrated_gauss")
_DISTURBANCE_KEYS = ("mag_disturbed", "mag_disturbance", "magnetic_disturbance")


def _first(diagnostics: dict, keys, n: int, width: int | None):
    for key in keys:
        value = diagnostics.get(key)
        if value is not None:
            value = np.asarray(value, dtype=float)
            if value.shape[0] == n and (
                width is None or value.ndim == 2 and value.shape[1] == width
            ):
                return value
    return None


def detector_columns(block: SampleBlock, params: ZuptParams) -> dict[str, np.ndarray]:
    """What the stationary detector (imuscope.core.motion.zupt) compares, as multiples of its thresholds:
    ``zupt_acc_ratio`` = |‖a‖ − 1 g| / acc_tolerance_g, ``zupt_gyro_ratio`` = ‖ω‖ /
    gyro_threshold_dps (clipped at DETECTOR_CLIP; NaN without a reading) and ``zupt_threshold``
    (1). The device counts as still once both stay below 1 for window_s."""
    acc = np.where(block.acc_valid[:, None], block.acc_g, np.nan)
    gyro = np.where(block.gyro_valid[:, None], block.gyro_dps, np.nan)
    acc_ratio, gyro_ratio = detector_ratios(acc, gyro, params)
    return {
        "zupt_acc_ratio": np.fmin(acc_ratio, DETECTOR_CLIP),
        "zupt_gyro_ratio": np.fmin(gyro_ratio, DETECTOR_CLIP),
        "zupt_threshold": np.ones(len(block)),
    }


TRUTH_COLUMNS = (
    "err_total_deg",
    "err_heading_deg",
    "err_inclination_deg",
    "true_pos_m_x",
    "true_pos_m_y",
    "true_pos_m_z",
)


COMPARE_ATTITUDE_COLUMNS = ("cmp_roll_deg", "cmp_pitch_deg", "cmp_yaw_deg")


def compare_attitude_columns(n: int, quat=None) -> dict[str, np.ndarray]:
    """The second attitude the attitude plot draws dashed (another engine's on the same samples,
    or the reference): Euler angles of ``quat`` (n, 4), NaN without one (live, most replays)."""
    if quat is None or len(quat) != n:
        return {name: np.full(n, np.nan) for name in COMPARE_ATTITUDE_COLUMNS}
    euler = quat_to_euler_deg(np.asarray(quat, dtype=float))
    return {name: euler[:, i] for i, name in enumerate(COMPARE_ATTITUDE_COLUMNS)}


def truth_columns(block: SampleBlock, results: Results | None) -> dict[str, np.ndarray]:
    """Against the log's ground truth (simulator, BROAD): the attitude errors in degrees (BROAD's
    total, heading, inclination; :mod:`imuscope.core.analysis.truth`) and the reference position, moved to start
    where the estimate starts. NaN without a truth (live, most logs) or where it is unknown."""
    if results is None or not block.has_truth:
        return reference_columns(len(block), None, None, None)
    reference = (
        None
        if block.true_pos_m is None
        else aligned_reference_position(block.true_pos_m, results.pos_m)
    )
    return reference_columns(len(block), results.quat, block.true_quat, reference)


def reference_columns(n: int, quat_est, quat_ref, reference_pos_m) -> dict[str, np.ndarray]:
    """The truth columns from an estimated and a reference attitude (N, 4) and the reference
    position (N, 3) as it is to be drawn (already aligned); None: not known (NaN columns)."""
    columns = {name: np.full(n, np.nan) for name in TRUTH_COLUMNS}
    if quat_est is not None and quat_ref is not None:
        for name, values in attitude_errors_deg(quat_est, quat_ref).items():
            columns[f"err_{name}_deg"] = values
    if reference_pos_m is not None:
        for i, axis in enumerate("xyz"):
            columns[f"true_pos_m_{axis}"] = np.asarray(reference_pos_m, dtype=float)[:, i]
    return columns


def display_columns(
    block: SampleBlock, results: Results | None, zupt_params: ZuptParams | None = None
) -> dict[str, np.ndarray]:
    """Columns named as in :data:`imuscope.core.session.plot_table.PLOTS` for the samples of ``block``;
    ``zupt_params``: the stationary detector's thresholds in use (default: the hand preset)."""
    n = len(block)
    columns: dict[str, np.ndarray] = {"time_s": block.time_s}

    def put_xyz(prefix: str, values: np.ndarray) -> None:
        for i, axis in enumerate("xyz"):
            columns[f"{prefix}_{axis}"] = values[:, i]

    acc = np.where(np.isfinite(block.acc_g), block.acc_g, np.nan)
    put_xyz("acc_g", acc)
    columns["acc_norm_g"] = np.linalg.norm(acc, axis=1)
    put_xyz("gyro_dps", block.gyro_dps)
    columns["gyro_norm_dps"] = np.linalg.norm(block.gyro_dps, axis=1)
    mag_raw = np.where(block.mag_valid[:, None], block.mag_gauss, np.nan)
    put_xyz("mag_raw_gauss", mag_raw)
    diagnostics = results.diagnostics if results is not None and len(results) == n else {}
    corrected = _first(diagnostics, _CORRECTED_MAG_KEYS, n, 3)
    mag = mag_raw if corrected is None else np.where(block.mag_valid[:, None], corrected, np.nan)
    put_xyz("mag_gauss", mag)
    columns["mag_norm_gauss"] = np.linalg.norm(mag, axis=1)

    if results is not None and len(results) == n:
        quat = np.asarray(results.quat, dtype=float)
        euler = quat_to_euler_deg(quat)
        columns["roll_deg"], columns["pitch_deg"], columns["yaw_deg"] = euler.T
        columns["compass_yaw_deg"] = compass_yaw_deg(
            quat, mag, euler[:, 2]
        )  # NaN on a dropout, or without a compass
        columns["qw"], columns["qx"], columns["qy"], columns["qz"] = quat.T
        put_xyz("lin_acc_mps2", np.asarray(results.lin_acc_mps2, dtype=float))
        velocity = np.asarray(results.vel_mps, dtype=float)
        put_xyz("vel_mps", velocity)
        columns["speed_mps"] = np.hypot(velocity[:, 0], velocity[:, 1])  # on the ground (E, N)
        put_xyz("pos_m", np.asarray(results.pos_m, dtype=float))
        sd = _first(
            diagnostics, ("pos_sd_m",), n, 3
        )  # the INS's σ east, north, up; NaN for other engines
        put_xyz("pos_sd_m", np.full((n, 3), np.nan) if sd is None else np.asarray(sd, dtype=float))
        columns["flag_stationary"] = np.asarray(results.stationary, dtype=float)
        disturbed = _first(diagnostics, _DISTURBANCE_KEYS, n, None)
        columns["flag_mag_disturbed"] = (
            np.zeros(n) if disturbed is None else (disturbed.reshape(n, -1)[:, 0] > 0).astype(float)
        )
        rejected = _first(diagnostics, ("acc_rejected",), n, None)
        columns["flag_acc_rejected"] = (
            np.zeros(n) if rejected is None else (rejected.reshape(n, -1)[:, 0] > 0).astype(float)
        )
        bias = _first(
            diagnostics, ("gyro_bias_dps",), n, 3
        )  # an engine without an estimate: no curve
        put_xyz("gyro_bias_dps", np.full((n, 3), np.nan) if bias is None else bias)
    else:
        nan = np.full(n, np.nan)
        for name in (
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "compass_yaw_deg",
            "qw",
            "qx",
            "qy",
            "qz",
            "speed_mps",
            "flag_stationary",
            "flag_mag_disturbed",
            "flag_acc_rejected",
        ):
            columns[name] = nan
        for prefix in ("lin_acc_mps2", "vel_mps", "pos_m", "pos_sd_m", "gyro_bias_dps"):
            put_xyz(prefix, np.full((n, 3), np.nan))
    columns.update(detector_columns(block, zupt_params or ZuptParams()))
    columns.update(
        truth_columns(block, results if results is not None and len(results) == n else None)
    )
    columns.update(compare_attitude_columns(n))

    columns["flag_mag_dropout"] = (~block.mag_valid).astype(float)
    # Saturated: a reading present (finite) but marked invalid by the driver.
    saturated = np.zeros(n, dtype=bool)
    for values, valid in ((block.acc_g, block.acc_valid), (block.gyro_dps, block.gyro_valid)):
        saturated |= np.all(np.isfinite(values), axis=1) & ~valid
    columns["flag_saturated"] = saturated.astype(float)
    return columns
