"""The ``ins`` engine: the error-state Kalman filter INS (imuscope.core.ins.filter) over a whole log.

    engine = get_engine("ins")                       # or "ins:acc_motion_noise_mps2_rthz=0.2"
    out = engine.process(block)                      # EngineOutput with .navigation
    engine.choice                                    # what the zero-velocity detector is, and why

Unlike the orientation engines, it estimates the motion too: its output's ``navigation`` holds
the velocity, the position, the rest it used and the position's standard deviation, which the
pipeline takes as they are instead of integrating the gravity-free acceleration itself.

The zero-velocity detector is the one the profile names (``--zupt-preset``: a threshold preset
or a literature detector, imuscope.core.motion.zupt), or else the ``auto`` choice (imuscope.core.ins.auto), which
classifies the log. When the log gives the filter nothing to hold on to — no rest at all, or
too short to classify — the engine says so (``choice["fallback"]``) and gives attitudes only,
from the ``smooth`` engine: the pipeline then integrates them the old way, with a warning.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.fusion.base import Engine, EngineOutput, block_from_state, block_to_state
from imuscope.core.fusion.inputs import InputState, nominal_interval_s
from imuscope.core.ins.filter import GRAVITY_ENU, forward, smooth
from imuscope.core.ins.noise import filter_noise
from imuscope.core.ins.parameters import INS_PARAMETERS
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock

PRIOR_WARNING_REACHES = 2.0
"""Hand-held with rests: a warning when the inertial data alone (no workspace prior) put the board
farther than this many reaches from its start at some rest."""
FOOT_DETECTORS = ("foot", "shoe", "ared", "amvd", "mbgtd")
"""Detectors that mean a foot: the stance height update applies (not for ``hand``, whose rests
are a board put down anywhere)."""

INITIAL_REST_S = 0.2
"""The initial attitude comes from the mean specific force over the first this many seconds of
rest (or of the log)."""
LEVEL_EVERY_S = 0.05
LEVEL_TOLERANCE_G = 0.05
LEVEL_GYRO_DPS = 60.0
"""The level update is used at most every LEVEL_EVERY_S (its errors are correlated), in motion
with |f| within LEVEL_TOLERANCE_G of 1 g and |ω| below LEVEL_GYRO_DPS, on hand-held logs only:
a foot's swing accelerates too hard and too briefly for it."""
COMPASS_EVERY_S = 0.1
"""The compass heading is used at most this often: its errors are correlated from sample to
sample, so using all 250 a second would make the filter far too sure of its heading."""
FIELD_NORM_TOLERANCE = 0.06
FIELD_DIP_TOLERANCE_DEG = 4.0
"""The compass is undisturbed while |B| is within 6 % of the log's median and its dip within 4°."""
UNCALIBRATED_FIELD_SPREAD = 0.08
"""A field strength at rest spread wider than this (5–95 %, relative) gets a warning: a calibrated
compass reads the same |B| at every heading; hard iron of 0.05 G in a 0.5 G field, ±10 %."""


def initial_attitude(acc_mps2: np.ndarray, mag=None) -> np.ndarray:
    """Rotation sensor→ENU (3, 3) that makes the mean specific force point up; heading from the
    horizontal magnetic field (``mag``, sensor frame, any unit) when given, else arbitrary.
    Readings that are not a specific force at rest (0.5–2 g, finite) are left out; with none
    left, the sensor's z axis is taken as up."""
    acc_mps2 = np.asarray(acc_mps2, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        norm = np.linalg.norm(acc_mps2, axis=1)
    plausible = np.isfinite(norm) & (norm > 0.5 * GRAVITY_MPS2) & (norm < 2.0 * GRAVITY_MPS2)
    up = np.mean(acc_mps2[plausible], axis=0) if plausible.any() else np.array([0.0, 0.0, 1.0])
    up = up / max(np.linalg.norm(up), 1e-9)
    if mag is not None:
        mag = np.asarray(mag, dtype=float)[plausible] if plausible.any() else None
    north_hint = None
    if mag is not None:  # compass dropouts (NaN rows) leave the others to average
        mag = mag[np.isfinite(mag).all(axis=1)]
    if mag is not None and len(mag):
        field = np.mean(mag, axis=0)
        horizontal = field - up * np.dot(field, up)
        if np.linalg.norm(horizontal) > 1e-6 * max(np.linalg.norm(field), 1e-12):
            north_hint = horizontal
    if north_hint is None:  # any horizontal direction: the sensor axis least aligned with up
        axis = np.eye(3)[int(np.argmin(np.abs(up)))]
        north_hint = axis - up * np.dot(axis, up)
    north = north_hint / np.linalg.norm(north_hint)
    east = np.cross(north, up)
    return np.vstack([east, north, up])  # rows: the world axes in the sensor frame


def rotation_to_quat(rot: np.ndarray) -> np.ndarray:
    """(n, 4) w-first quaternions of (n, 3, 3) rotation matrices (Shepperd's method, vectorised)."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(rot).as_quat()
    quat = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    quat[quat[:, 0] < 0] *= -1.0
    return quat


def undisturbed_field(mag_b: np.ndarray, acc_mps2: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """(n,) bool: compass samples to use: field strength and dip near the log's median, thinned
    to one every COMPASS_EVERY_S."""
    n = len(mag_b)
    finite = np.isfinite(mag_b).all(axis=1)
    if finite.sum() < 10:
        return np.zeros(n, bool)
    norm = np.linalg.norm(mag_b, axis=1)
    acc_norm = np.linalg.norm(acc_mps2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        dip = np.degrees(
            np.arcsin(np.clip(np.einsum("ij,ij->i", mag_b, acc_mps2) / (norm * acc_norm), -1, 1))
        )
    # the dip needs the accelerometer to show up: in a foot's swing it does not, and the swings'
    # dips must not set the reference either (they pulled the median off every stance's dip)
    level = finite & (np.abs(acc_norm / GRAVITY_MPS2 - 1.0) < 0.05)
    if level.sum() < 10:
        return np.zeros(n, bool)
    ok = level & (np.abs(norm / np.nanmedian(norm[level]) - 1.0) < FIELD_NORM_TOLERANCE)
    ok &= np.abs(dip - np.nanmedian(dip[level])) < FIELD_DIP_TOLERANCE_DEG
    slot = np.floor((time_s - time_s[0]) / COMPASS_EVERY_S)
    first_in_slot = np.r_[True, np.diff(slot) > 0]
    return ok & first_in_slot


def compass_warnings(mag_b: np.ndarray, acc_mps2: np.ndarray, used: bool) -> list[str]:
    """Warnings on the compass heading: none usable, or a field strength that changes with the
    attitude while the sensor is level and still enough (|f| within 5 % of g) — an uncalibrated
    compass (hard iron), whose heading is off by an error that turns with the heading."""
    if not used:
        return [
            "no undisturbed compass readings: the heading is the start's field's, then the gyro's alone"
        ]
    norm = np.linalg.norm(mag_b, axis=1)
    level = np.isfinite(norm) & (
        np.abs(np.linalg.norm(acc_mps2, axis=1) / GRAVITY_MPS2 - 1.0) < 0.05
    )
    if level.sum() < 10:
        return []
    low, high = np.percentile(norm[level], [5, 95])
    spread = (high - low) / np.median(norm[level])
    if spread <= UNCALIBRATED_FIELD_SPREAD:
        return []
    return [
        f"the field strength at rest varies by {100 * spread:.0f} % (5–95 %): the compass looks uncalibrated "
        "or disturbed, and its heading may be off by tens of degrees (imuscope calibrate compass)"
    ]


def level_samples(inputs, still) -> np.ndarray:
    """(n,) bool: where the level pseudo-measurement applies (LEVEL_* above)."""
    acc_norm = np.linalg.norm(inputs.acc_g, axis=1)
    gyro_norm = np.linalg.norm(inputs.gyro_dps, axis=1)
    calm = (~still) & (np.abs(acc_norm - 1.0) < LEVEL_TOLERANCE_G) & (gyro_norm < LEVEL_GYRO_DPS)
    slot = np.floor((inputs.time_s - inputs.time_s[0]) / LEVEL_EVERY_S)
    return calm & np.r_[True, np.diff(slot) > 0]


class InsEngine(Engine):
    """The INS filter with zero-velocity updates and, offline, the RTS smoother."""

    name = "ins"
    description = (
        "error-state Kalman filter INS: strapdown at the sensor rate, zero-velocity updates at rest, "
        "compass heading while undisturbed, RTS smoother; estimates position and its uncertainty"
    )
    causal = False
    parameters = INS_PARAMETERS

    def __init__(self, profile=None, **params):
        super().__init__(profile, **params)
        self._pending: list[SampleBlock] = []
        self.choice: dict = {}
        self.choices: list[dict] = []  # one per run between silences, as processed (for reports)
        self.rest_bounded_run = (
            None  # the last hand-held run's imuscope.core.ins.rest_bounded result (its vel_sd)
        )

    def _update(self, block: SampleBlock) -> EngineOutput:
        self._pending.append(block)
        return EngineOutput.empty()

    def finish(self) -> EngineOutput:
        if not self._pending:
            return EngineOutput.empty()
        block = SampleBlock.concat(self._pending)
        self._pending = []
        return self.navigate(block)

    def navigate(self, block: SampleBlock) -> EngineOutput:
        """The whole log (one run without a silence) → attitudes and the motion."""
        from imuscope.core.calibration.apply import normalize_profile
        from imuscope.core.ins.auto import choose_detector

        values = self.parameter_values()
        profile = normalize_profile(self.profile)
        interval = nominal_interval_s(block.time_s)
        inputs = InputState(interval).prepare(block, gyro_offsets_dps=None, need_mag=False)
        n = len(inputs)
        acc = inputs.acc_mps2
        gyro = inputs.gyro_radps
        dt = np.asarray(inputs.dt_s, dtype=float).copy()
        dt[0] = 0.0
        choice = choose_detector(block, profile, inputs)
        choice["start_s"] = float(block.time_s[0]) if len(block) else 0.0
        self.choice = choice
        self.choices.append(choice)
        if choice.get("fallback"):
            return self._fallback(block, choice)
        if choice.get("navigation") == "rest-bounded":
            return self._rest_bounded(block, choice, inputs, values)
        still = choice["stationary"]
        use_compass = bool(values["compass"]) and block.has_sensor("mag")
        mag_b, usable = None, None
        if use_compass:
            mag_b = np.where(block.mag_valid[:, None], block.mag_gauss, np.nan)
            usable = undisturbed_field(mag_b, acc, inputs.time_s)
            use_compass = usable.sum() >= 10
            choice.setdefault("warnings", []).extend(compass_warnings(mag_b, acc, use_compass))
        choice["compass"] = bool(use_compass)
        # without heading updates the start's field still gives the heading (else a sensor axis)
        start_mag = mag_b
        level = None
        if values["level_sd_mps2"] > 0 and str(choice.get("detector", "")).split(":")[0] == "hand":
            level = level_samples(inputs, still)
        choice["level"] = level is not None
        detector_name = str(choice.get("detector", "")).split(":")[0]
        on_foot = choice.get("kind") == "foot-mounted walk" or detector_name in FOOT_DETECTORS
        choice["stance_height"] = bool(on_foot and values["stance_height_sd_m"] > 0)
        noise = filter_noise(
            values,
            profile,
            gyro_calibrated=profile.get("gyro_offsets_dps") is not None,
            heading=use_compass,
            level=level is not None,
            stance_height=choice["stance_height"],
        )
        pos, vel, rot, pos_var = (
            np.zeros((n, 3)),
            np.zeros((n, 3)),
            np.zeros((n, 3, 3)),
            np.zeros((n, 3)),
        )
        acc_bias, gyro_bias = np.zeros((n, 3)), np.zeros((n, 3))
        flagged = np.zeros(n, bool)
        restarts = []
        start, origin = 0, np.zeros(3)
        while start < n:
            part = slice(start, n)
            rot0 = self._start_attitude(
                acc[part], still[part], interval, None if start_mag is None else start_mag[part]
            )
            run = forward(
                acc[part],
                gyro[part],
                np.r_[0.0, dt[start + 1 :]],
                still[part],
                still[part],
                noise,
                rot0,
                mag=mag_b[part] if use_compass else None,
                heading_ok=usable[part] if use_compass else None,
                level_ok=None if level is None else level[part],
            )
            got = len(run)
            result = (
                smooth(run, acc[part], gyro[part], np.r_[0.0, dt[start + 1 :]], noise)
                if values["smoother"]
                else run
            )
            stop = start + got
            pos[start:stop] = result.pos + origin
            vel[start:stop], rot[start:stop], pos_var[start:stop] = (
                result.vel,
                result.rot,
                result.pos_var,
            )
            acc_bias[start:stop], gyro_bias[start:stop] = result.acc_bias, result.gyro_bias
            if run.diverged_at is None:
                break
            # diverged at `stop`: restart there from rest, the position where it was; the samples
            # since the last zero-velocity update are suspect
            failed = stop
            last_rest = np.flatnonzero(still[start:failed])
            flagged[start + (int(last_rest[-1]) if len(last_rest) else 0) : failed + 1] = True
            restarts.append(float(block.time_s[failed]))
            origin = pos[failed - 1].copy() if failed > start else origin
            if failed == start:  # not even one sample: copy the last good one and move on
                pos[failed] = origin
                if failed:
                    rot[failed] = rot[failed - 1]
                start = failed + 1
            else:
                start = failed
        choice["restarts_s"] = restarts
        if restarts:
            choice["warnings"].append(
                f"the filter diverged and restarted at {', '.join(f'{t:.3f}' for t in restarts)} s "
                "(samples flagged in ins_flagged)"
            )
        specific_force_enu = np.einsum("nij,nj->ni", rot, acc - acc_bias)
        lin = specific_force_enu + GRAVITY_ENU
        quat = rotation_to_quat(rot)
        navigation = {
            "vel_mps": vel,
            "pos_m": pos,
            "stationary": still.copy(),
            "pos_sd_m": np.sqrt(np.maximum(pos_var, 0.0)),
        }
        diagnostics = {
            "gyro_bias_dps": np.degrees(gyro_bias),
            "ins_flagged": flagged,
            "gyro_bridged": inputs.gyro_bridged,
            "acc_bridged": inputs.acc_bridged,
        }
        return EngineOutput(
            quat, diagnostics, lin_acc_mps2=lin, inputs=inputs, navigation=navigation
        )

    @staticmethod
    def _start_attitude(acc, still, interval, mag):
        """From the first rest (INITIAL_REST_S of it), else the log's first INITIAL_REST_S."""
        count = max(1, int(round(INITIAL_REST_S / interval)))
        rest = np.flatnonzero(still[: max(count * 20, count)])
        rows = rest[:count] if len(rest) >= max(2, count // 2) else np.arange(min(count, len(acc)))
        return initial_attitude(acc[rows], None if mag is None else mag[rows])

    def _rest_bounded(self, block: SampleBlock, choice: dict, inputs, values: dict) -> EngineOutput:
        """Hand-held with rests (imuscope.core.ins.rest_bounded): the smooth engine's attitude, the
        translation filtered and smoothed between the rests."""
        from imuscope.core.fusion.imuscope_engines import SmoothEngine
        from imuscope.core.ins.rest_bounded import RestBoundedNoise, navigate

        out = SmoothEngine(profile=self.profile, tauAcc=values["hand_tau_acc_s"]).process(block)
        lin = out.lin_acc_mps2
        if lin is None:
            from imuscope.core.motion.integration import linear_acceleration_enu

            lin = linear_acceleration_enu(out.quat, inputs.acc_g)
        dt = np.asarray(inputs.dt_s, dtype=float).copy()
        dt[0] = 0.0
        still = np.asarray(choice["stationary"], bool)
        noise = RestBoundedNoise(
            acc_noise=values["hand_acc_noise_mps2_rthz"],
            bias_walk=values["hand_acc_error_walk_mps2_rts"],
            zero_velocity_sd=values["zero_velocity_sd_mps"],
        )
        reach = values["hand_reach_m"]
        run = navigate(lin, dt, still, noise, reach_m=reach)
        self.rest_bounded_run = run
        choice["restarts_s"] = []
        if reach > 0:
            choice["reason"] = choice.get("reason", "") + (
                f"; the hand-held workspace prior: the board within "
                f"{reach:g} m (1σ) of its start (hand_reach_m)"
            )
        if reach > 0 and run.diverged_at is None and still.any():
            # where the inertial data alone would put the board at its rests: beyond the reach,
            # the position shown is the prior's doing, and the user is told so
            free = navigate(lin, dt, still, noise)
            drift = (
                float(np.linalg.norm(free.pos[still], axis=1).max())
                if free.diverged_at is None
                else np.inf
            )
            if drift > PRIOR_WARNING_REACHES * reach:
                choice["warnings"].append(
                    f"the inertial data alone put the board {drift:.2f} m from its start at a rest, beyond the "
                    f"hand-held reach ({reach:g} m, hand_reach_m): the position is held near the start by the "
                    "workspace prior (a hand-held board stays within arm's reach), not resolved by the IMU"
                )
        if run.diverged_at is not None:
            at = float(block.time_s[run.diverged_at])
            choice["fallback"] = f"the rest-bounded filter failed at {at:.3f} s"
            choice["warnings"].append(
                f"no INS for this log (the rest-bounded filter failed at {at:.3f} s); attitude "
                "from the smooth engine and the plain integration instead, whose position drifts"
            )
            return out
        navigation = {
            "vel_mps": run.vel,
            "pos_m": run.pos,
            "stationary": still.copy(),
            "pos_sd_m": np.repeat(run.pos_sd[:, None], 3, axis=1),
        }
        diagnostics = dict(out.diagnostics)
        diagnostics["ins_flagged"] = np.zeros(len(block), bool)
        return EngineOutput(
            out.quat, diagnostics, lin_acc_mps2=lin, inputs=inputs, navigation=navigation
        )

    def _fallback(self, block: SampleBlock, choice: dict) -> EngineOutput:
        from imuscope.core.fusion.imuscope_engines import SmoothEngine

        out = SmoothEngine(profile=self.profile).process(block)
        return out

    def choice_summary(self) -> dict:
        """What the engine chose for the log and why, JSON-able (for ``process --json`` and the
        report): per run between silences, the detector's preset, the log's kind, the detector,
        the reason, the fallback (None: the INS ran), compass/level use, restarts, warnings."""
        keys = (
            "preset",
            "kind",
            "detector",
            "reason",
            "fallback",
            "navigation",
            "compass",
            "level",
            "stance_height",
            "restarts_s",
            "warnings",
        )
        runs = [{key: choice.get(key) for key in keys} for choice in self.choices]
        warnings = [w for choice in self.choices for w in choice.get("warnings", [])]
        if len(self.choices) > 1:
            starts = ", ".join(
                f"{choice.get('start_s', float('nan')):.3f}" for choice in self.choices[1:]
            )
            warnings.insert(
                0,
                f"{len(self.choices) - 1} silence(s) in the log (samples resume at {starts} s): the INS "
                "starts over after each, from an unknown velocity and heading",
            )
        first = runs[0] if runs else {}
        mounting = {
            "kind": first.get("kind"),
            "reason": first.get("reason"),
            "detector": first.get("detector"),
            "fallback": first.get("fallback"),
            "navigation": first.get("navigation"),
        }
        return {"mounting": mounting, "runs": runs, "warnings": warnings}

    def get_state(self) -> dict:
        return {"pending": [block_to_state(b) for b in self._pending]}

    def set_state(self, state: dict) -> None:
        self._pending = [
            b for b in (block_from_state(s) for s in state.get("pending", [])) if b is not None
        ]
