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
tolerance, not bit for bit (documented in ``tests/core/fusion/test_fusion_engines.py``).
"""

from __future__ import annotations

import imufusion
import numpy as np

from imuscope.core.fusion.base import Engine, EngineOutput, block_from_state, block_to_state
from imuscope.core.fusion.inputs import InputState, nominal_interval_s
from imuscope.core.params import Parameter
from imuscope.core.samples import SampleBlock

GYRO_RANGE_DPS = 2000.0
"""Gyro full scale given to Fusion (its angular-rate recovery triggers near it). The 1056 saturates
at ±400 °/s, but imuscope marks saturated samples invalid and bridges them before Fusion sees them,
so the recovery is left to the larger ranges of imported logs (x-io's gait walk reaches 630 °/s)."""


class ImufusionEngine(Engine):
    """``fusion``: x-io Fusion AHRS. Params: gain, acceleration_rejection_deg, magnetic_rejection_deg,
    rejection_timeout_s, bias_threshold_dps, bias_period_s."""

    name = "fusion"
    description = (
        "x-io Fusion AHRS (imufusion 1.3), ENU, gain 0.5, rejection 10°, run-time gyro offset"
    )
    # what x-io's documentation says each does; the gyro range is the device's, not a tuning
    parameters = (
        Parameter(
            "gain",
            0.5,
            "",
            "how strongly the accelerometer and compass correct the gyro (0: gyro alone)",
            0.0,
            10.0,
        ),
        Parameter(
            "acceleration_rejection_deg",
            10.0,
            "°",
            "an accelerometer reading this far from the "
            "expected gravity is ignored (0: never ignored)",
            0.0,
            180.0,
        ),
        Parameter(
            "magnetic_rejection_deg",
            10.0,
            "°",
            "a compass reading this far from the expected field is ignored (0: never ignored)",
            0.0,
            180.0,
        ),
        Parameter(
            "rejection_timeout_s",
            5.0,
            "s",
            "longest time readings are ignored before the filter starts over from them",
            0.0,
            600.0,
        ),
        Parameter(
            "bias_threshold_dps",
            3.0,
            "°/s",
            "run-time gyro offset: below this rate on every axis the board counts as still",
            0.0,
            100.0,
        ),
        Parameter(
            "bias_period_s",
            3.0,
            "s",
            "run-time gyro offset: how long it must be still before the offset is learnt",
            0.0,
            600.0,
        ),
    )

    def __init__(
        self,
        profile=None,
        sample_interval_s: float | None = None,
        gain: float = 0.5,
        acceleration_rejection_deg: float = 10.0,
        magnetic_rejection_deg: float = 10.0,
        rejection_timeout_s: float = 5.0,
        gyroscope_range_dps: float = GYRO_RANGE_DPS,
        bias_threshold_dps: float = 3.0,
        bias_period_s: float = 3.0,
    ):
        super().__init__(
            profile,
            sample_interval_s=sample_interval_s,
            gain=gain,
            acceleration_rejection_deg=acceleration_rejection_deg,
            magnetic_rejection_deg=magnetic_rejection_deg,
            rejection_timeout_s=rejection_timeout_s,
            gyroscope_range_dps=gyroscope_range_dps,
            bias_threshold_dps=bias_threshold_dps,
            bias_period_s=bias_period_s,
        )
        self._inputs = InputState(sample_interval_s)
        self._ahrs = None
        self._bias = None
        self._last_quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._mag_disturbed = False  # Fusion's last verdict on a compass reading
        self._held: SampleBlock | None = None  # a lone first sample, until the interval is known

    def _build(self, restore: dict | None = None):
        self._ahrs, self._bias = make_ahrs_and_bias(self.params, 1.0 / self._inputs.nominal_dt_s)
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
        quat, bias, acc_rejected, mag_disturbed = self._run(inputs)
        diag = {
            "gyro_bias_dps": bias,
            "acc_rejected": acc_rejected,
            "mag_disturbed": mag_disturbed,
            "gyro_bridged": inputs.gyro_bridged,
            "acc_bridged": inputs.acc_bridged,
        }
        return EngineOutput(quat, diag, inputs=inputs)

    def _run(self, inputs):
        """The per-sample loop: ``imufusion.Bias`` → ``Ahrs.update`` → the attitude, the offset and
        the rejection flags, for every sample of ``inputs``.

        Written for speed: the per-call cost is the library's, so the loop adds as little as it
        can around it. imufusion works in float32 and an f32 row costs it a quarter of the time
        an f64 row does (it casts every argument: 0.21 against 0.76 µs an ``update``), so the
        readings are cast once per block, the same rounding the library would apply; rows come
        from iterating the arrays (indexing costs ~70 ns a row); the library's methods are looked
        up once. The numbers are a plain per-sample loop's bit for bit
        (``tests/core/fusion/test_fusion_speed_path.py``)."""
        n = len(inputs)
        gyro32 = inputs.gyro_dps.astype(np.float32)
        acc32 = inputs.acc_g.astype(np.float32)
        mag_ok = inputs.mag_ok.tolist()
        # NaN where the compass reading is missing: those rows take the 6D update
        mag32 = inputs.mag_gauss.astype(np.float32)
        dts = inputs.dt_s.tolist()
        ahrs, offset = self._ahrs, self._bias
        update, update_6d = ahrs.update, ahrs.update_no_magnetometer
        set_period, get_quat = ahrs.set_sample_period, ahrs.get_quaternion
        get_states, correct, get_offset = ahrs.get_internal_states, offset.update, offset.get_offset
        if self.params["bias_threshold_dps"] == 0.0:
            # run-time offset off: no rate is below a zero threshold, so imufusion.Bias would only
            # subtract its (frozen) offset; done here once for the block, in f32 as Fusion does it
            gyro32 = gyro32 - np.asarray(get_offset(), dtype=np.float32)
            correct = None
        # each output grows as raw bytes, copied while the library's fresh array is in the cache:
        # appending the arrays and joining them at the end cost twice as much (cache misses)
        quats, offsets, acc_rejected, mag_disturbed = (
            bytearray(),
            bytearray(),
            bytearray(),
            bytearray(),
        )
        add_quat, add_offset = quats.__iadd__, offsets.__iadd__  # not `+=`: numpy would broadcast
        add_acc_rejected, add_mag_disturbed = acc_rejected.append, mag_disturbed.append
        last_period = None
        last, disturbed = np.asarray(self._last_quat, dtype=np.float32), self._mag_disturbed
        for gyro, acc, mag, dt, has_mag in zip(gyro32, acc32, mag32, dts, mag_ok):
            if dt <= 0.0:  # a repeated timestamp: no update, the last attitude again
                add_quat(last)
                add_offset(get_offset())
                add_acc_rejected(False)
                add_mag_disturbed(disturbed)
                continue
            if dt != last_period:
                set_period(dt)
                last_period = dt
            if correct is not None:
                gyro = correct(gyro)
            if has_mag:
                update(gyro, acc, mag)
                states = get_states()
                # Fusion "ignores" the compass on a 6D update too, but a missing reading is no
                # disturbance: the flag holds its last verdict through a compass gap (as VQF's does)
                disturbed = states.magnetometer_ignored
            else:
                update_6d(gyro, acc)
                states = get_states()
            last = get_quat()
            add_quat(last)
            add_offset(get_offset())
            add_acc_rejected(states.accelerometer_ignored)
            add_mag_disturbed(disturbed)
        self._last_quat = np.array(last, dtype=float)
        self._mag_disturbed = disturbed
        quat = np.frombuffer(quats, np.float32).reshape(n, 4).astype(float)
        bias = np.frombuffer(offsets, np.float32).reshape(n, 3).astype(float)
        return (
            quat,
            bias,
            np.frombuffer(acc_rejected, bool).copy(),
            np.frombuffer(mag_disturbed, bool).copy(),
        )

    def finish(self):
        if self._held is not None and self._ahrs is None:
            held, self._held = self._held, None
            self._inputs.nominal_dt_s = self._inputs.nominal_dt_s or 0.004
            return self._update(held)
        return EngineOutput.empty()

    def get_state(self):
        state = {"inputs": self._inputs.to_dict(), "ahrs": None, "held": block_to_state(self._held)}
        if self._ahrs is not None:
            state["ahrs"] = {
                "quat": [float(x) for x in self._last_quat],
                "bias_dps": [float(x) for x in self._bias.get_offset()],
                "startup": bool(self._ahrs.get_flags().startup),
                "mag_disturbed": bool(self._mag_disturbed),
            }
        return state

    def set_state(self, state):
        self._inputs = InputState.from_dict(state["inputs"])
        self._held = block_from_state(state.get("held"))
        self._ahrs = None
        self._mag_disturbed = False
        if state.get("ahrs") is not None:
            self._build(state["ahrs"])


def make_ahrs_and_bias(params: dict, rate_hz: float):
    """(``imufusion.Ahrs``, ``imufusion.Bias``) set up as the ``fusion`` engine runs them, from the
    engine's ``params`` (gain, angles in °, timeout in s, offset threshold °/s and period s) and the
    nominal sample rate, Hz. Also the bench's bare loop's, so that both run the same filter."""
    p = params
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
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(settings)
    bias = imufusion.Bias()
    bias_settings = imufusion.BiasSettings()
    bias_settings.sample_rate = rate_hz
    bias_settings.stationary_threshold = p["bias_threshold_dps"]
    bias_settings.stationary_period = p["bias_period_s"]
    bias.set_settings(bias_settings)
    return ahrs, bias
