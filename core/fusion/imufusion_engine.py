"""x-io Fusion (Madgwick's revised AHRS, thesis ch. 7) through ``imufusion`` 1.3.

imufusion 1.3's API (pinned ``>=1.3,<1.4``: 1.2 had different settings): ``AhrsSettings(
sample_rate, convention, gain, gyroscope_range, acceleration_rejection, magnetic_rejection,
rejection_timeout)``, ``Ahrs.set_sample_period(s)``, ``Ahrs.update(gyro °/s, acc g, mag any unit)``,
``update_no_magnetometer``. With ``CONVENTION_ENU`` its quaternion is sensor→ENU, w-first — the
imuscope convention. The gyro offset is tracked at run time with ``imufusion.Bias``, as x-io's
advanced example does.

Real Δt: ``set_sample_period`` is called with every sample's own interval; a repeated timestamp
(Δt = 0) skips the update and repeats the last attitude (as x-io's gait example guards it).

State: imufusion exposes no internal state, so ``get_state`` records the attitude, the bias
offset and the startup flag; restoring continues from them exactly in attitude, but the
library's rejection timers restart — after a restore the output agrees to within a small
tolerance, not bit for bit (documented in ``tests/test_fusion_engines.py``).
"""

from __future__ import annotations

import imufusion
import numpy as np

from core.fusion.base import Engine, EngineOutput, block_from_state, block_to_state
from core.fusion.inputs import InputState, nominal_interval_s
from core.fusion.parameters import Parameter
from core.samples import SampleBlock

GYRO_RANGE_DPS = 2000.0
"""Gyro full scale given to Fusion (its angular-rate recovery triggers near it). The 1056 saturates
at ±400 °/s, but imuscope marks saturated samples invalid and bridges them before Fusion sees them,
so the recovery is left to the larger ranges of imported logs (x-io's gait walk reaches 630 °/s)."""


class ImufusionEngine(Engine):
    """``fusion``: x-io Fusion AHRS. Params: gain, acceleration_rejection_deg, magnetic_rejection_deg,
    rejection_timeout_s, bias_threshold_dps, bias_period_s."""

    name = "fusion"
    description = "x-io Fusion AHRS (imufusion 1.3), ENU, gain 0.5, rejection 10°, run-time gyro offset"
    # what x-io's documentation says each does; the gyro range is the device's, not a tuning
    parameters = (
        Parameter("gain", 0.5, "", "how strongly the accelerometer and compass correct the gyro (0: gyro "
                  "alone)", 0.0, 10.0),
        Parameter("acceleration_rejection_deg", 10.0, "°", "an accelerometer reading this far from the "
                  "expected gravity is ignored (0: never ignored)", 0.0, 180.0),
        Parameter("magnetic_rejection_deg", 10.0, "°", "a compass reading this far from the expected field "
                  "is ignored (0: never ignored)", 0.0, 180.0),
        Parameter("rejection_timeout_s", 5.0, "s", "longest time readings are ignored before the filter "
                  "starts over from them", 0.0, 600.0),
        Parameter("bias_threshold_dps", 3.0, "°/s", "run-time gyro offset: below this rate on every axis the "
                  "board counts as still", 0.0, 100.0),
        Parameter("bias_period_s", 3.0, "s", "run-time gyro offset: how long it must be still before the "
                  "offset is learnt", 0.0, 600.0),
    )

    def __init__(self, profile=None, sample_interval_s: float | None = None, gain: float = 0.5,
                 acceleration_rejection_deg: float = 10.0, magnetic_rejection_deg: float = 10.0,
                 rejection_timeout_s: float = 5.0, gyroscope_range_dps: float = GYRO_RANGE_DPS, bias_threshold_dps: float = 3.0, bias_period_s: float = 3.0):
        super().__init__(profile, sample_interval_s=sample_interval_s, gain=gain,
                         acceleration_rejection_deg=acceleration_rejection_deg,
                         magnetic_rejection_deg=magnetic_rejection_deg, rejection_timeout_s=rejection_timeout_s,
                         gyroscope_range_dps=gyroscope_range_dps,
                         bias_threshold_dps=bias_threshold_dps, bias_period_s=bias_period_s)
        self._inputs = InputState(sample_interval_s)
        self._ahrs = None
        self._bias = None
        self._last_quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._mag_disturbed = False  # Fusion's last verdict on a compass reading
        self._held: SampleBlock | None = None  # a lone first sample, until the interval is known

    def _build(self, restore: dict | None = None):
        rate_hz = 1.0 / self._inputs.nominal_dt_s
        p = self.params
        # Set every field by attribute: imufusion 1.3.3's constructor ignores some keywords
        # (convention=ENU passed to AhrsSettings(...) stays NWU — found on BROAD, a 90° heading error).
        settings = imufusion.AhrsSettings()
        settings.sample_rate = rate_hz
        settings.convention = imufusion.CONVENTION_ENU
        settings.gain = p["gain"]
        settings.gyroscope_range = p["gyroscope_range_dps"]
        settings.acceleration_rejection = p["acceleration_rejection_deg"]
        settings.magnetic_rejection = p["magnetic_rejection_deg"]
        # imufusion 1.3 counts the rejection timeout in samples (as 1.2's recovery_trigger_period):
        # passing seconds (5) gave 20 ms of rejection and 66° on BROAD's attached-magnet trial
        settings.rejection_timeout = p["rejection_timeout_s"] * rate_hz
        self._ahrs = imufusion.Ahrs()
        self._ahrs.set_settings(settings)
        self._bias = imufusion.Bias()
        bias_settings = imufusion.BiasSettings()
        bias_settings.sample_rate = rate_hz
        bias_settings.stationary_threshold = p["bias_threshold_dps"]
        bias_settings.stationary_period = p["bias_period_s"]
        self._bias.set_settings(bias_settings)
        if restore:
            if not restore["startup"]:
                self._ahrs.skip_startup()
            self._ahrs.set_quaternion(np.asarray(restore["quat"], dtype=float))
            self._bias.set_offset(np.asarray(restore["bias_dps"], dtype=float))
            self._last_quat = np.asarray(restore["quat"], dtype=float)
            self._mag_disturbed = bool(restore.get("mag_disturbed", False))

    def _update(self, block):
        if self._ahrs is None:
            if self._held is not None:
                block = SampleBlock.concat([self._held, block])
                self._held = None
            if self._inputs.nominal_dt_s is None:
                if len(block) < 2:
                    self._held = block
                    return EngineOutput.empty()
                self._inputs.nominal_dt_s = nominal_interval_s(block.time_s)
            self._build()
        inputs = self._inputs.prepare(block)
        n = len(inputs)
        quat = np.empty((n, 4))
        bias = np.empty((n, 3))
        acc_rejected = np.zeros(n, bool)
        mag_disturbed = np.zeros(n, bool)
        ahrs, offset = self._ahrs, self._bias
        gyro, acc, mag, dt, mag_ok = inputs.gyro_dps, inputs.acc_g, inputs.mag_gauss, inputs.dt_s, inputs.mag_ok
        last_period = None
        last, disturbed = self._last_quat, self._mag_disturbed
        for i in range(n):
            if dt[i] <= 0.0:
                quat[i] = last
                bias[i] = offset.get_offset()
                mag_disturbed[i] = disturbed
                continue
            if dt[i] != last_period:
                ahrs.set_sample_period(dt[i])
                last_period = dt[i]
            g = offset.update(gyro[i])
            if mag_ok[i]:
                ahrs.update(g, acc[i], mag[i])
            else:
                ahrs.update_no_magnetometer(g, acc[i])
            last = ahrs.get_quaternion()
            quat[i] = last
            bias[i] = offset.get_offset()
            states = ahrs.get_internal_states()
            acc_rejected[i] = states.accelerometer_ignored
            # Fusion "ignores" the compass on a 6D update too, but a missing reading is no
            # disturbance: the flag holds its last verdict through a compass gap (as VQF's does)
            if mag_ok[i]:
                disturbed = states.magnetometer_ignored
            mag_disturbed[i] = disturbed
        self._last_quat = np.array(last, dtype=float)
        self._mag_disturbed = disturbed
        diag = {"gyro_bias_dps": bias, "acc_rejected": acc_rejected, "mag_disturbed": mag_disturbed,
                "gyro_bridged": inputs.gyro_bridged, "acc_bridged": inputs.acc_bridged}
        return EngineOutput(quat, diag, inputs=inputs)

    def finish(self):
        if self._held is not None and self._ahrs is None:
            held, self._held = self._held, None
            self._inputs.nominal_dt_s = self._inputs.nominal_dt_s or 0.004
            return self._update(held)
        return EngineOutput.empty()

    def get_state(self):
        state = {"inputs": self._inputs.to_dict(), "ahrs": None, "held": block_to_state(self._held)}
        if self._ahrs is not None:
            state["ahrs"] = {"quat": [float(x) for x in self._last_quat],
                             "bias_dps": [float(x) for x in self._bias.get_offset()],
                             "startup": bool(self._ahrs.get_flags().startup),
                             "mag_disturbed": bool(self._mag_disturbed)}
        return state

    def set_state(self, state):
        self._inputs = InputState.from_dict(state["inputs"])
        self._held = block_from_state(state.get("held"))
        self._ahrs = None
        self._mag_disturbed = False
        if state.get("ahrs") is not None:
            self._build(state["ahrs"])
