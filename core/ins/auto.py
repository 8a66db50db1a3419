"""The ``auto`` zero-velocity preset: what kind of log this is, and the detector that suits it.

No truth is used: the log is classified from its own strides, rests and dynamics.

- **foot-mounted** (walking, running, stairs): the strides of ``imuscope.core.motion.gait`` (a steady
  cadence), or at least ``MIN_FOOT_SWINGS`` motion phases of 0.2–2.5 s between stances, each
  with a swing above ``FOOT_SWING_DPS`` and an impact above ``FOOT_IMPACT_G``, most of them
  (``FOOT_STANCE_SHARE``) ending in a stance of ``FOOT_STANCE_S`` or more (a board shaken hard
  by hand reaches both, but only reverses between its "swings"). Detector: SHOE over a 25 ms
  centred window, its threshold *chosen per log* from the stance-onset velocities of the filter
  (imuscope.core.ins.stance_threshold: the threshold at which the velocity the filter predicts when it
  first calls the foot still is smallest; a running foot's stance is never as quiet as a walking
  one's, and the best threshold per PyShoe trial spans 10⁴ … 2·10⁶). The impact rule
  (``adaptive_shoe_threshold``: ``SHOE_THRESHOLD_AT_3G`` × (p99 |f| / 3 g) ^
  ``SHOE_IMPACT_EXPONENT``) still finds the stances the classification counts.
- **still**: rest (the hand-held threshold detector) in ≥ 95 % of the log. Detector: hand.
- **hand-held with rests**: rests of ≥ ``MIN_REST_S`` between motions. Detector: hand; the
  navigation: ``imuscope.core.ins.rest_bounded`` (the translation's Kalman filter and RTS smoother
  bounded by the rests, the tilt from the smooth engine), not the 15-state INS, which leaves the
  tilt in motion to the gyro (BROAD 14: 3.5 m; docs/dead-reckoning.md).
  ``--engine ins --zupt-preset hand`` still runs the 15-state INS on such a log.
- **rigid / vehicle, no rests**: no rest of ``MIN_REST_S`` anywhere: nothing bounds an INS's
  velocity, so it is not used (``fallback``): the attitude-only pipeline, with a warning.
- **too short** (< ``MIN_LOG_S``): not classified; the fallback, with a warning.
- **gaps**: too many bridged readings (``MAX_BRIDGED_SHARE``, ``MAX_BRIDGED_RUN_S``): not
  classified; the fallback, with a warning naming how many and where.

Live, ``imuscope.core.ins.live_mounting`` runs ``classify`` over the stream's latest window.

An explicit ``--zupt-preset`` (in the profile's ``zupt``) is used as it is, whatever the log.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.ins.detectors import statistic
from imuscope.core.motion.zupt import (
    LITERATURE_DETECTORS,
    ZUPT_PRESETS,
    StationaryDetector,
    ZuptParams,
    detector_spec,
    parse_detector_spec,
    requested_detector,
)

MIN_LOG_S = 2.0
MIN_REST_S = 0.3
STILL_SHARE = 0.95
SHOE_THRESHOLD_AT_3G = 6.3e4
SHOE_IMPACT_EXPONENT = 3.5
SHOE_THRESHOLD_RANGE = (1.0e4, 1.0e7)
FOOT_WINDOW_S = 0.025
MIN_FOOT_SWINGS = 6
FOOT_SWING_DPS = 150.0
FOOT_IMPACT_G = 1.5
FOOT_SWING_S = (0.2, 2.5)
FOOT_STANCE_S = 0.02
FOOT_STANCE_SHARE = 0.8
"""A foot's swing ends in a stance that lasts (a walk's 0.2–0.4 s, a run's 0.06–0.15 s); a board
shaken by hand only reverses, and many of the detector's "stances" there are a few samples long:
a log is foot-mounted by its swings only if at least FOOT_STANCE_SHARE of them are followed by a
stance of at least FOOT_STANCE_S. Chosen on every shared recording by the procedure that
``benchmarks/bench_ins_classifier.py`` cross-validates (leave-one-out: 31 of 33 right; on all
33: none wrong). BROAD 16, a fast hand-held translation with 5.7 g shakes: 69 swings, 75 % of
them so followed; the irregular foot trials 86–100 %. The margin is thin on both sides."""


def _rest_runs_s(stationary: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """Durations of the runs of rest, s."""
    padded = np.concatenate([[False], stationary, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    starts, stops = edges[0::2], edges[1::2] - 1
    return time_s[stops] - time_s[starts] if len(starts) else np.zeros(0)


def detector_mask(spec: str, acc_g, gyro_dps, time_s, interval_s: float) -> np.ndarray:
    """(n,) bool rest of the detector ``spec`` (a threshold preset or a literature detector)."""
    name, values = parse_detector_spec(spec)
    acc_g, gyro_dps = (
        np.nan_to_num(np.asarray(acc_g, float)),
        np.nan_to_num(np.asarray(gyro_dps, float)),
    )
    if name in ZUPT_PRESETS:
        params = ZuptParams(**{**ZUPT_PRESETS[name].to_dict(), **values})
        return StationaryDetector(params).detect(acc_g, gyro_dps, interval_s)
    params = {p.name: values.get(p.name, p.default) for p in LITERATURE_DETECTORS[name]}
    window = max(1, int(round(params["window_s"] / interval_s)))
    from imuscope.core.samples import GRAVITY_MPS2

    value = statistic(name, acc_g * GRAVITY_MPS2, np.radians(gyro_dps), window)
    threshold = next(v for k, v in params.items() if k != "window_s")
    return value < threshold


def adaptive_shoe_threshold(acc_g, gyro_dps=None, interval_s: float | None = None) -> float:
    """The SHOE threshold for a foot-mounted log, from its impacts (module docstring)."""
    impacts_g = float(np.percentile(np.linalg.norm(np.nan_to_num(acc_g), axis=1), 99))
    low, high = SHOE_THRESHOLD_RANGE
    return float(
        np.clip(SHOE_THRESHOLD_AT_3G * (impacts_g / 3.0) ** SHOE_IMPACT_EXPONENT, low, high)
    )


def foot_swings(time_s, acc_g, gyro_dps, interval_s: float, min_stance_s: float = 0.0) -> int:
    """Motion phases between stances that look like a foot's swing (module docstring), counted
    when the stance after them lasts at least ``min_stance_s`` (s); the stances are SHOE's with
    the impact-adapted threshold (a running foot's stance is too short and too shaken for the
    foot preset's thresholds)."""
    spec = detector_spec(
        "shoe", {"window_s": FOOT_WINDOW_S, "shoe_threshold": adaptive_shoe_threshold(acc_g)}
    )
    stance = detector_mask(spec, acc_g, gyro_dps, time_s, interval_s)
    padded = np.concatenate([[True], stance, [True]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    starts, stops = edges[0::2], edges[1::2]  # motion phases [start, stop)
    if not len(starts):
        return 0
    gyro2 = np.einsum("ij,ij->i", gyro_dps, gyro_dps)
    acc2 = np.einsum("ij,ij->i", acc_g, acc_g)
    bounds = np.column_stack([starts, np.minimum(stops, len(stance) - 1)]).ravel()
    peak_gyro2 = np.maximum.reduceat(np.r_[gyro2, 0.0], bounds)[::2]
    peak_acc2 = np.maximum.reduceat(np.r_[acc2, 0.0], bounds)[::2]
    duration = time_s[np.minimum(stops, len(time_s) - 1)] - time_s[starts]
    low, high = FOOT_SWING_S
    swing = (
        (duration > low)
        & (duration < high)
        & (peak_gyro2 > FOOT_SWING_DPS**2)
        & (peak_acc2 > FOOT_IMPACT_G**2)
    )
    if min_stance_s > 0:
        stance_after_s = np.r_[
            time_s[np.minimum(starts[1:], len(time_s) - 1)]
            - time_s[np.minimum(stops[:-1], len(time_s) - 1)],
            np.inf,
        ]
        swing &= stance_after_s >= min_stance_s
    return int(np.count_nonzero(swing))


def classify(block, inputs) -> dict:
    """{"kind", "reason", ...} of a log (module docstring); ``inputs``: its cleaned EngineInputs."""
    from imuscope.core.motion.gait import find_strides

    time_s = inputs.time_s
    duration = float(time_s[-1] - time_s[0]) if len(time_s) else 0.0
    interval = float(np.median(np.diff(time_s)[np.diff(time_s) > 0])) if len(time_s) > 2 else 0.004
    if duration < MIN_LOG_S:
        return {
            "kind": "too short",
            "reason": f"{duration:.2f} s of samples; classifying needs ≥ {MIN_LOG_S:g} s",
        }
    strides = find_strides(time_s, inputs.acc_g, inputs.gyro_dps, interval)
    if strides.is_walk or strides.is_gait:
        return {
            "kind": "foot-mounted walk",
            "strides": len(strides),
            "reason": f"{len(strides)} strides at a steady cadence (swing > 200 °/s, heel strike > 2 g)",
        }
    swings = foot_swings(time_s, inputs.acc_g, inputs.gyro_dps, interval)
    planted = (
        foot_swings(time_s, inputs.acc_g, inputs.gyro_dps, interval, FOOT_STANCE_S) if swings else 0
    )
    if swings >= MIN_FOOT_SWINGS and planted >= FOOT_STANCE_SHARE * swings:
        return {
            "kind": "foot-mounted walk",
            "strides": swings,
            "reason": f"{swings} foot swings between stances (> {FOOT_SWING_DPS:g} °/s with an impact > "
            f"{FOOT_IMPACT_G:g} g), {100 * planted / swings:.0f} % of them ending in a stance of "
            f"≥ {FOOT_STANCE_S:g} s: an irregular gait (running, stairs, turns)",
        }
    not_foot = ""
    if swings >= MIN_FOOT_SWINGS:
        not_foot = (
            f"; {swings} swings, but only {100 * planted / swings:.0f} % end in a stance of ≥ {FOOT_STANCE_S:g} s "
            f"(a foot: ≥ {100 * FOOT_STANCE_SHARE:.0f} %)"
        )
    evidence = max(
        len(strides), swings
    )  # strides or swings seen, too few or too irregular for a foot
    rest = StationaryDetector(ZUPT_PRESETS["hand"]).detect(inputs.acc_g, inputs.gyro_dps, interval)
    runs = _rest_runs_s(rest, time_s)
    share = float(rest.mean())
    long_rests = int(np.sum(runs >= MIN_REST_S))
    if share >= STILL_SHARE:
        return {
            "kind": "still",
            "rest_share": share,
            "gait_evidence": evidence,
            "reason": f"at rest in {100 * share:.0f} % of the log",
        }
    if long_rests:
        return {
            "kind": "hand-held with rests",
            "rest_share": share,
            "rests": long_rests,
            "gait_evidence": evidence,
            "reason": f"{long_rests} rests of ≥ {MIN_REST_S:g} s ({100 * share:.0f} % of the log at rest), "
            f"not a walk ({len(strides)} strides{not_foot})",
        }
    return {
        "kind": "rigid/vehicle, no rests",
        "rest_share": share,
        "gait_evidence": evidence,
        "reason": f"no rest of {MIN_REST_S:g} s anywhere: nothing bounds the velocity{not_foot}",
    }


MAX_BRIDGED_SHARE = 0.01
MAX_BRIDGED_RUN_S = 0.1
MAX_UNREMARKED_BRIDGED = 2  # samples at the very start held without a warning
"""A run with more than MAX_BRIDGED_SHARE of its samples bridged (a missing or saturated gyro or
accelerometer reading held from the sample before, imuscope.core.fusion.inputs), or one stretch of them
longer than MAX_BRIDGED_RUN_S, is not given to the INS: over a held reading the strapdown
integrates a motion that did not happen, and nothing in the filter knows it."""


def bridged_gaps(inputs) -> tuple[str | None, str | None]:
    """(fallback reason or None, warning or None) for the bridged samples of ``inputs``."""
    bridged = np.asarray(inputs.gyro_bridged, bool) | np.asarray(inputs.acc_bridged, bool)
    if not bridged.any():
        return None, None
    time_s = inputs.time_s
    padded = np.concatenate([[False], bridged, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    starts, stops = edges[0::2], edges[1::2] - 1
    interval = float(np.median(np.diff(time_s))) if len(time_s) > 2 else 0.0
    longest = int(np.argmax(time_s[stops] - time_s[starts]))
    longest_s = float(time_s[stops[longest]] - time_s[starts[longest]] + interval)
    what = (
        f"{int(bridged.sum())} samples ({100 * bridged.mean():.1f} %) with a missing or saturated gyro/accelerometer "
        f"reading, the longest stretch {longest_s:.3f} s at {time_s[starts[longest]]:.3f} s"
    )
    if bridged.mean() > MAX_BRIDGED_SHARE or longest_s > MAX_BRIDGED_RUN_S:
        return f"gaps in the readings: {what}", None
    if len(starts) == 1 and starts[0] == 0 and stops[0] < MAX_UNREMARKED_BRIDGED:
        return None, None  # only the first row or two (sensors of an export starting apart)
    return None, f"{what}: held from the sample before; the position there is less certain"


def choose_detector(block, profile, inputs) -> dict:
    """The detector for this log: {"preset": "auto" or the spec asked for, "detector": spec,
    "kind", "reason", "stationary": (n,) bool, "fallback": None or why, "warnings": [...]}."""
    interval = (
        float(np.median(np.diff(inputs.time_s)[np.diff(inputs.time_s) > 0]))
        if len(inputs) > 2
        else 0.004
    )
    asked = requested_detector(profile)
    if asked is not None and asked != "auto":
        still = detector_mask(asked, inputs.acc_g, inputs.gyro_dps, inputs.time_s, interval)
        gap_warning = next((w for w in bridged_gaps(inputs) if w), None)
        choice = {
            "preset": asked,
            "detector": asked,
            "kind": "as asked",
            "reason": "--zupt-preset (or the profile) names it",
            "stationary": still,
            "fallback": None,
            "warnings": [gap_warning] if gap_warning else [],
        }
        if not still.any():
            choice["warnings"].append(
                f"the {asked} detector finds no rest in this log: the INS velocity is unbounded"
            )
        return choice
    gaps, gap_warning = bridged_gaps(inputs)
    if gaps is not None:
        return {
            "preset": "auto",
            "kind": "gaps",
            "reason": gaps,
            "detector": None,
            "stationary": np.zeros(len(inputs), bool),
            "fallback": gaps,
            "warnings": [
                f"no INS for this log ({gaps}); attitude from the smooth engine and the plain "
                "integration instead, whose position drifts"
            ],
        }
    found = classify(block, inputs)
    choice = {
        "preset": "auto",
        **found,
        "fallback": None,
        "warnings": [gap_warning] if gap_warning else [],
    }
    if found["kind"] == "foot-mounted walk":
        from imuscope.core.ins.stance_threshold import choose_foot_threshold

        found_threshold = choose_foot_threshold(inputs, profile, "shoe", FOOT_WINDOW_S)
        spec = detector_spec(
            "shoe",
            {
                "window_s": FOOT_WINDOW_S,
                "shoe_threshold": float(f"{found_threshold.threshold:.3g}"),
            },
        )
        choice["reason"] += f"; {found_threshold.summary()}"
    elif found["kind"] == "still":
        spec = "hand"
    elif found["kind"] == "hand-held with rests":
        spec = "hand"
        choice["navigation"] = "rest-bounded"
        choice["reason"] += (
            "; hand detector; the translation filtered and smoothed between the rests, the tilt from the "
            "smooth engine (imuscope.core.ins.rest_bounded)"
        )
    else:
        choice.update(
            detector=None,
            stationary=np.zeros(len(inputs), bool),
            fallback=f"{found['kind']}: {found['reason']}",
        )
        choice["warnings"].append(
            f"no INS for this log ({found['kind']}: {found['reason']}); attitude from the "
            "smooth engine and the plain integration instead, whose position drifts"
        )
        return choice
    choice["detector"] = spec
    choice["stationary"] = detector_mask(
        spec, inputs.acc_g, inputs.gyro_dps, inputs.time_s, interval
    )
    return choice
