"""The report's method (``../shared/spec/seed-method.md``) as an engine, with its errors fixed.

Two variants, both vectorised over whole blocks:

- ``seed`` (gyroscope variant, the report's final method): initial attitude from gravity and
  compass (tilt-compensated e-compass, the printed ``*`` typo fixed to ``+``, ``atan2`` instead of
  ``atan``); the gyro, less a constant per-device drift correction (profile ``gyro_drift_dps``),
  integrated into the attitude change since the start; a 10-sample moving average of that
  attitude; the acceleration taken from the middle of the window (5 samples back) — so the output
  lags the input by 5 samples, as the report says.
- ``seed-compass``: attitude from accelerometer + compass per sample, with the compass-latency
  compensation: the compass attitude is paired with the accelerometer sample k older (k from the
  profile's ``compass_latency_samples``/``compass_latency_ms``, default 12 ms / interval).

Gravity removal in both: rotate the negated initial gravity by the attitude change
(``Ap'' = [−A0, 0] · M(R_Δ)``, see ``report_matrices``) and **add** it to the current reading (the
report says "difference"; with Ap'' already negated, cancelling gravity is a sum). The result,
rotated into ENU and scaled to m/s², is the engine's ``lin_acc_mps2``.

Angles: the report's Rx, Ry are our roll (about x) and pitch (about y) of a ZYX attitude; its Rz,
with the ENU-frame e-compass formula, is the yaw measured from **North** (x towards magnetic
north ⇒ Rz = 0), so the ENU yaw is Rz + 90°. Proven against scipy in tests/core/fusion/test_fusion_seed.py.

Where its error comes from (BROAD): the gyro variant has no correction after the start, so every
residual bias integrates into heading and inclination drift; the compass variant trusts the
accelerometer's tilt during motion, so linear acceleration tilts the attitude.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.frames import quat_from_euler_deg, quat_rotate, quat_rotate_inverse
from imuscope.core.fusion.base import Engine, EngineOutput
from imuscope.core.fusion.inputs import InputState
from imuscope.core.params import Parameter
from imuscope.core.calibration.apply import compass_latency_samples, normalize_profile
from imuscope.core.fusion.quat_scan import (
    cumulative_product,
    normalize4,
    qmul4,
    rotate4,
    rotvec_to_quat4,
)
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock


# --- the report's formulas -------------------------------------------------------------------
def attitude_angles(acc, mag):
    """Report's initial-attitude formulas, fixed: (Rx, Ry, Rz) in rad from gravity and compass.

    acc (…, 3) specific force, any unit (at rest +1 g on the up axis); mag (…, 3), any unit, may be
    NaN (then Rz is NaN). Rx = roll, Ry = pitch (ZYX, ENU); Rz = yaw from North.
    """
    acc = np.asarray(acc, dtype=float)
    mag = np.asarray(mag, dtype=float)
    gx, gy, gz = acc[..., 0], acc[..., 1], acc[..., 2]
    rx_, ry_, rz_ = mag[..., 0], mag[..., 1], mag[..., 2]
    rx = np.arctan2(gy, gz)
    sx, cx = np.sin(rx), np.cos(rx)
    ry = np.arctan2(-gx, gy * sx + gz * cx)  # fix: the report prints gy·sin(Rx) * gz·cos(Rx)
    sy, cy = np.sin(ry), np.cos(ry)
    rz = np.arctan2(rz_ * sx - ry_ * cx, rx_ * cy + ry_ * sy * sx + rz_ * sy * cx)
    return rx, ry, rz


def printed_attitude_angles(acc, mag):
    """The formulas exactly as the report prints them (atan, ``*`` in the Ry denominator).

    Kept only so that tests can show where the printed version goes wrong.
    """
    acc = np.asarray(acc, dtype=float)
    mag = np.asarray(mag, dtype=float)
    gx, gy, gz = acc[..., 0], acc[..., 1], acc[..., 2]
    rx_, ry_, rz_ = mag[..., 0], mag[..., 1], mag[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        rx = np.arctan(gy / gz)
        ry = np.arctan(-gx / (gy * np.sin(rx) * gz * np.cos(rx)))
        rz = np.arctan(
            (rz_ * np.sin(rx) - ry_ * np.cos(rx))
            / (rx_ * np.cos(ry) + ry_ * np.sin(ry) * np.sin(rx) + rz_ * np.sin(ry) * np.cos(rx))
        )
    return rx, ry, rz


def angles_to_quat(rx, ry, rz) -> np.ndarray:
    """Report angles (rad) → quaternion sensor→ENU, w-first. NaN Rz (no compass) → ENU yaw 0."""
    yaw_enu = np.where(np.isfinite(rz), np.rad2deg(rz) + 90.0, 0.0)
    return quat_from_euler_deg(np.stack([np.rad2deg(rx), np.rad2deg(ry), yaw_enu], axis=-1))


def remove_gravity_report(acc_g, quat, q0, a0_g) -> np.ndarray:
    """Report's gravity removal, step by step → ENU linear acceleration, m/s² (…, 3).

    expected −gravity now: Ap'' = R_Δᵀ(−A0) with R_Δ = R_0ᵀ R_now (in the report's 4×4 form
    ``[−A0, 0] · M(R_Δ)``, see ``report_matrices``); linear = A_now + Ap'' (a sum), then to ENU.
    """
    ap2 = quat_rotate_inverse(quat, quat_rotate(q0, -np.asarray(a0_g, dtype=float)))
    return quat_rotate(quat, acc_g + ap2) * GRAVITY_MPS2


def remove_gravity_fast(acc_g_3n, quat_4n, q0, a0_g) -> np.ndarray:
    """Same result as :func:`remove_gravity_report` in one rotation, (3, n) layout:
    R_now·(A + R_Δᵀ(−A0)) = R_now·A − R_0·A0, since R_now R_Δᵀ = R_0."""
    gravity0 = quat_rotate(q0, np.asarray(a0_g, dtype=float))
    world = rotate4(quat_4n, acc_g_3n)
    world -= gravity0[:, None]
    world *= GRAVITY_MPS2
    return world


# --- the engine ------------------------------------------------------------------------------
class SeedEngine(Engine):
    """The report's method. Params: variant ("gyro"|"compass"), window_samples (10),
    init_samples (20: still samples averaged for the initial attitude)."""

    name = "seed"
    description = "the report's method: gyro variant (10-sample mean, 5-sample delay, constant drift correction)"
    parameters = (
        Parameter(
            "window_samples",
            10,
            "samples",
            "length of the moving average of the gyro attitude "
            "(the report: 10); the acceleration is taken from its middle",
            1,
            1000,
        ),
        Parameter(
            "init_samples",
            20,
            "samples",
            "still samples averaged for the initial attitude",
            1,
            100000,
        ),
    )

    def __init__(
        self,
        profile=None,
        variant: str = "gyro",
        window_samples: int = 10,
        init_samples: int = 20,
        sample_interval_s: float | None = None,
    ):
        if variant not in ("gyro", "compass"):
            raise ValueError(f"seed variant must be 'gyro' or 'compass', not {variant!r}")
        super().__init__(
            profile,
            variant=variant,
            window_samples=window_samples,
            init_samples=init_samples,
            sample_interval_s=sample_interval_s,
        )
        p = normalize_profile(profile)
        self.variant = variant
        self.window = int(window_samples)
        self.init_samples = int(init_samples)
        self.drift_dps = np.asarray(p.get("gyro_drift_dps", np.zeros(3)), dtype=float)
        self._profile_norm = p
        self._reset(sample_interval_s)

    def _reset(self, sample_interval_s=None):
        self._inputs = InputState(sample_interval_s)
        self._preinit: list[SampleBlock] = []
        self._initialised = False
        self._a0 = np.array([0.0, 0.0, 1.0])
        self._q0 = np.array([1.0, 0.0, 0.0, 0.0])
        self._delay = None
        self._dq_last = np.array([1.0, 0.0, 0.0, 0.0])
        self._dq_history = np.tile([1.0, 0.0, 0.0, 0.0], (max(self.window - 1, 0), 1))
        self._last_mag = np.full(3, np.nan)
        self._last_source = None
        self._pending = {
            "acc_g": np.zeros((0, 3)),
            "gyro_bridged": np.zeros(0, bool),
            "acc_bridged": np.zeros(0, bool),
        }
        self._run_inputs: list | None = None  # during process(): the inputs of each _run

    @property
    def lookahead_samples(self) -> int:
        return self._delay if self._delay is not None else self.window // 2

    # initialisation: average the first still samples
    def _initialise(self, block: SampleBlock):
        inputs = InputState(self._inputs.nominal_dt_s).prepare(block[: self.init_samples])
        self._a0 = inputs.acc_g.mean(axis=0)
        mags = inputs.mag_gauss[inputs.mag_ok]
        mag0 = mags.mean(axis=0) if len(mags) else np.full(3, np.nan)
        self._q0 = angles_to_quat(*attitude_angles(self._a0, mag0))
        if self.variant == "gyro":
            self._delay = self.window // 2
        else:
            interval = self._inputs.nominal_dt_s
            self._delay = compass_latency_samples(self._profile_norm, interval)
        self._initialised = True

    def process(self, block: SampleBlock) -> EngineOutput:
        """Whole recording in one call. From a fresh start the recording goes through one
        ``_run``, so its cleaned inputs line up with the n estimates row for row and are handed
        on (the pipeline then does not prepare them again; streamed blocks do not line up: the
        output lags the input by the compass-latency delay)."""
        fresh = not self._initialised and not self._preinit
        self._run_inputs = []
        try:
            out = super().process(block)
            runs = self._run_inputs
        finally:
            self._run_inputs = None  # streamed blocks keep nothing
        whole = runs[0] if fresh and len(runs) == 1 else None
        if whole is not None and len(whole) == len(out):
            out.inputs = whole
        return out

    def _update(self, block):
        if self._inputs.nominal_dt_s is None:
            from imuscope.core.fusion.inputs import nominal_interval_s

            self._inputs.nominal_dt_s = nominal_interval_s(block.time_s)
        if not self._initialised:
            self._preinit.append(block)
            have = sum(len(b) for b in self._preinit)
            if have < self.init_samples:
                return EngineOutput.empty()
            block = SampleBlock.concat(self._preinit)
            self._preinit = []
            self._initialise(block)
        return self._run(block)

    def finish(self):
        parts = []
        if not self._initialised and self._preinit:
            block = SampleBlock.concat(self._preinit)
            self._preinit = []
            self._initialise(block)
            parts.append(self._run(block))
        if len(self._pending["acc_g"]):
            # End of the recording: the held-back samples take the latest attitude source.
            n = len(self._pending["acc_g"])
            source = np.repeat(self._last_source[:, None], n, axis=1)
            parts.append(self._emit(self._pending, source))
            self._pending = {k: v[:0] for k, v in self._pending.items()}
        return EngineOutput.concat(parts)

    def _sources(self, inputs) -> np.ndarray:
        """Per new sample, what the attitude is computed from, (k, n): the window-mean gyro
        attitude change Δq (4, n), or the held compass reading (3, n)."""
        n = len(inputs)
        if self.variant == "gyro":
            omega = np.deg2rad(inputs.gyro_dps - self.drift_dps).T * inputs.dt_s
            dq = cumulative_product(self._dq_last, rotvec_to_quat4(omega), normalize=False)
            self._dq_last = dq[:, -1].copy()
            history = np.concatenate([self._dq_history.T, dq], axis=1) if self.window > 1 else dq
            total = history[:, 0:n].copy()
            for k in range(1, self.window):
                total += history[:, k : k + n]
            if self.window > 1:
                self._dq_history = history[:, -(self.window - 1) :].T.copy()
            return normalize4(total)
        mag = inputs.mag_gauss
        ok = inputs.mag_ok
        index = np.where(ok, np.arange(n), -1)
        np.maximum.accumulate(index, out=index)
        held = np.where(index[:, None] >= 0, mag[np.maximum(index, 0)], self._last_mag)
        self._last_mag = held[-1].copy()
        return held.T

    def _emit(self, pending: dict, source: np.ndarray) -> EngineOutput:
        acc = pending["acc_g"]
        if self.variant == "gyro":
            quat4 = normalize4(qmul4(self._q0[:, None], source))
        else:
            quat4 = angles_to_quat(*attitude_angles(acc, source.T)).T
        lin = remove_gravity_fast(acc.T, quat4, self._q0, self._a0)
        n = len(acc)
        diag = {
            "gyro_bias_dps": np.broadcast_to(self.drift_dps, (n, 3)),
            "mag_disturbed": np.zeros(n, bool),
            "acc_rejected": np.zeros(n, bool),
            "gyro_bridged": pending["gyro_bridged"],
            "acc_bridged": pending["acc_bridged"],
        }
        # transposed views, no copies: (n, 4) / (n, 3) arrays in component-major memory, which the
        # pipeline's (3, n) integration reads without copying
        return EngineOutput(quat4.T, diag, lin.T)

    def _run(self, block) -> EngineOutput:
        inputs = self._inputs.prepare(block)
        if self._run_inputs is not None:
            self._run_inputs.append(inputs)
        sources = self._sources(inputs)
        self._last_source = sources[:, -1].copy()
        pending = {
            "acc_g": np.concatenate([self._pending["acc_g"], inputs.acc_g]),
            "gyro_bridged": np.concatenate([self._pending["gyro_bridged"], inputs.gyro_bridged]),
            "acc_bridged": np.concatenate([self._pending["acc_bridged"], inputs.acc_bridged]),
        }
        held = len(self._pending["acc_g"])
        n = len(inputs)
        delay = self._delay
        emit = max(0, held + n - delay)
        # output e pairs pending sample e with the source of the sample `delay` later
        first_source = delay - held
        out = self._emit(
            {k: v[:emit] for k, v in pending.items()},
            sources[:, first_source : first_source + emit],
        )
        self._pending = {k: v[emit:].copy() for k, v in pending.items()}
        return out

    # --- state -----------------------------------------------------------------------------
    def get_state(self):
        from imuscope.core.fusion.base import to_jsonable

        if self._preinit:
            pre = SampleBlock.concat(self._preinit)
            preinit = {
                "time_s": pre.time_s,
                "acc_g": pre.acc_g,
                "gyro_dps": pre.gyro_dps,
                "mag_gauss": np.where(np.isfinite(pre.mag_gauss), pre.mag_gauss, None),
                "acc_valid": pre.acc_valid,
                "gyro_valid": pre.gyro_valid,
                "mag_valid": pre.mag_valid,
            }
        else:
            preinit = None
        return to_jsonable(
            {
                "inputs": self._inputs.to_dict(),
                "initialised": self._initialised,
                "preinit": preinit,
                "a0_g": self._a0,
                "q0": self._q0,
                "delay": self._delay,
                "dq_last": self._dq_last,
                "dq_history": self._dq_history,
                "last_mag": np.where(np.isfinite(self._last_mag), self._last_mag, None),
                "last_source": self._last_source,
                "pending": self._pending,
            }
        )

    def set_state(self, state):
        self._reset()
        self._inputs = InputState.from_dict(state["inputs"])
        self._initialised = bool(state["initialised"])
        pre = state.get("preinit")
        if pre:
            self._preinit = [
                SampleBlock(
                    time_s=pre["time_s"],
                    acc_g=pre["acc_g"],
                    gyro_dps=pre["gyro_dps"],
                    mag_gauss=np.array(pre["mag_gauss"], dtype=float),
                    acc_valid=pre["acc_valid"],
                    gyro_valid=pre["gyro_valid"],
                    mag_valid=pre["mag_valid"],
                )
            ]
        arr = lambda v, shape=None: (
            np.array(v, dtype=float) if shape is None else np.array(v, dtype=float).reshape(shape)
        )
        self._a0 = arr(state["a0_g"])
        self._q0 = arr(state["q0"])
        self._delay = state["delay"]
        self._dq_last = arr(state["dq_last"])
        self._dq_history = arr(state["dq_history"], (-1, 4))
        self._last_mag = arr(state["last_mag"])
        self._last_source = None if state["last_source"] is None else arr(state["last_source"])
        p = state["pending"]
        self._pending = {
            "acc_g": arr(p["acc_g"], (-1, 3)),
            "gyro_bridged": np.array(p["gyro_bridged"], bool),
            "acc_bridged": np.array(p["acc_bridged"], bool),
        }


class SeedCompassEngine(SeedEngine):
    name = "seed-compass"
    description = "the report's compass variant: e-compass attitude per sample, compass-latency pairing (k samples)"
    parameters = SeedEngine.parameters[1:]  # no gyro window: the compass gives each attitude

    def __init__(self, profile=None, **params):
        params.setdefault("variant", "compass")
        super().__init__(profile, **params)
