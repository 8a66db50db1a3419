"""VQF (Laidig & Seel 2023) through the ``vqf`` package: online, and offline as a building block.

VQF outputs the attitude of the sensor in an ENU-based frame (x East, y North, z Up), w-first,
sensor→earth — the same convention as imuscope and as BROAD's ``opt_quat`` (checked by the BROAD
benchmark and ``tests/core/fusion/test_fusion_engines.py``).

Real per-sample Δt: VQF works with one fixed gyro sampling time ``gyrTs``. We construct it with
the log's nominal interval and scale each gyro sample by Δt/Ts, so the strapdown integration
(rate × Ts) integrates exactly rate × Δt. A repeated timestamp (Δt = 0) then adds no rotation.
Missing compass samples are fed as the zero vector, which VQF skips (6D update for that sample).
"""

from __future__ import annotations

import numpy as np
from vqf import VQF, offlineVQF

from imuscope.core.fusion.base import (
    Engine,
    EngineOutput,
    block_from_state,
    block_to_state,
    to_jsonable,
)
from imuscope.core.fusion.inputs import InputState, nominal_interval_s
from imuscope.core.params import Parameter
from imuscope.core.samples import SampleBlock

# VQF's own parameters (vqf 2.x ``VQFParams``), their defaults, units and meaning as its
# documentation gives them; the ranges are ours: wide, but keeping out values that make no sense.
VQF_PARAMETERS = (
    Parameter(
        "tauAcc",
        3.0,
        "s",
        "accelerometer low-pass time constant: smaller trusts the accelerometer's "
        "inclination more, larger the gyro",
        0.01,
        1000.0,
    ),
    Parameter(
        "tauMag",
        9.0,
        "s",
        "heading correction time constant: smaller trusts the compass more, larger the gyro",
        0.01,
        1000.0,
    ),
    Parameter(
        "motionBiasEstEnabled",
        True,
        "",
        "estimate the gyro bias while moving (from the inclination correction)",
    ),
    Parameter("restBiasEstEnabled", True, "", "detect rest and estimate the gyro bias from it"),
    Parameter(
        "magDistRejectionEnabled",
        True,
        "",
        "detect magnetic disturbances and stop (or slow) the heading correction during them",
    ),
    Parameter("biasSigmaInit", 0.5, "°/s", "uncertainty of the gyro bias at the start", 0.0, 20.0),
    Parameter(
        "biasForgettingTime",
        100.0,
        "s",
        "time for the bias uncertainty to grow from 0 to 0.1 °/s (the bias filter's system noise)",
        0.1,
        100000.0,
    ),
    Parameter(
        "biasClip",
        2.0,
        "°/s",
        "largest gyro bias expected; also keeps a slow steady turn from passing for rest",
        0.01,
        100.0,
    ),
    Parameter(
        "biasSigmaMotion",
        0.1,
        "°/s",
        "converged bias uncertainty while moving (smaller: faster convergence)",
        0.001,
        20.0,
    ),
    Parameter(
        "biasVerticalForgettingFactor",
        0.0001,
        "",
        "weight pulling the unobservable vertical bias to zero while moving",
        0.0,
        1.0,
    ),
    Parameter(
        "biasSigmaRest",
        0.03,
        "°/s",
        "converged bias uncertainty at rest (smaller: faster convergence)",
        0.001,
        20.0,
    ),
    Parameter(
        "restMinT",
        1.5,
        "s",
        "how long the readings must stay near their low-passed values to count as rest",
        0.01,
        600.0,
    ),
    Parameter(
        "restFilterTau",
        0.5,
        "s",
        "time constant of the rest detector's low-pass reference",
        0.01,
        60.0,
    ),
    Parameter("restThGyr", 2.0, "°/s", "rest detector's angular-rate threshold", 0.01, 100.0),
    Parameter("restThAcc", 0.5, "m/s²", "rest detector's acceleration threshold", 0.01, 20.0),
    Parameter(
        "magCurrentTau",
        0.05,
        "s",
        "low-pass of the field's norm and dip for the disturbance test (-1: none)",
        -1.0,
        10.0,
    ),
    Parameter(
        "magRefTau",
        20.0,
        "s",
        "how fast the reference field follows the undisturbed field",
        0.1,
        10000.0,
    ),
    Parameter(
        "magNormTh",
        0.1,
        "",
        "disturbance threshold on the field strength, relative to the reference (0.1 = 10 %)",
        0.001,
        10.0,
    ),
    Parameter("magDipTh", 10.0, "°", "disturbance threshold on the field's dip angle", 0.1, 90.0),
    Parameter(
        "magNewTime",
        20.0,
        "s",
        "time in a new homogeneous field (while turning) before it is accepted",
        0.0,
        10000.0,
    ),
    Parameter(
        "magNewFirstTime",
        5.0,
        "s",
        "the same for the first field, when there is none yet",
        0.0,
        10000.0,
    ),
    Parameter(
        "magNewMinGyr",
        20.0,
        "°/s",
        "turn rate below which time does not count towards accepting a new field",
        0.0,
        2000.0,
    ),
    Parameter(
        "magMinUndisturbedTime",
        0.5,
        "s",
        "time within the thresholds before the field counts as undisturbed again",
        0.0,
        600.0,
    ),
    Parameter(
        "magMaxRejectionTime",
        60.0,
        "s",
        "longest full rejection of a disturbed field; after it, the heading is corrected slowly",
        0.0,
        100000.0,
    ),
    Parameter(
        "magRejectionFactor",
        2.0,
        "",
        "how much slower the heading correction is after the longest rejection",
        1.0,
        1000.0,
    ),
)


def vqf_parameters(tau_mag_s: float | None = None) -> tuple[Parameter, ...]:
    """VQF's parameters, with another default ``tauMag`` for imuscope's retuned engines."""
    if tau_mag_s is None:
        return VQF_PARAMETERS
    return tuple(p.with_default(tau_mag_s) if p.name == "tauMag" else p for p in VQF_PARAMETERS)


def _vqf_arrays(inputs, ts_s: float):
    """(gyro rad/s scaled by Δt/Ts, acc m/s², mag µT with 0 where missing), each (n, 3) C-contiguous,
    as VQF takes them. Converted in place, one new array each: every fresh array costs page faults
    on first touch, which were a third of the wrapper's time around ``updateBatch``."""
    gyr = np.deg2rad(inputs.gyro_dps)
    gyr *= (inputs.dt_s / ts_s)[:, None]
    acc = inputs.acc_mps2
    mag = inputs.mag_microtesla
    if not inputs.mag_ok.all():
        mag[~inputs.mag_ok] = 0.0
    return np.ascontiguousarray(gyr), np.ascontiguousarray(acc), np.ascontiguousarray(mag)


def _diagnostics(inputs, out: dict, use_mag: bool) -> dict:
    n = len(inputs)
    diag = {
        "gyro_bias_dps": np.rad2deg(np.asarray(out["bias"], dtype=float).reshape(n, 3)),
        "rest_detected": np.asarray(out["restDetected"], dtype=bool).reshape(n),
        # VQF starts out "disturbed" and holds the flag while no compass reading comes; without
        # any reading yet (a 6-axis log) there is no field to be disturbed
        "mag_disturbed": (
            np.asarray(out["magDistDetected"], dtype=bool).reshape(n) & inputs.mag_seen
            if use_mag and "magDistDetected" in out
            else np.zeros(n, bool)
        ),
        "acc_rejected": np.zeros(n, bool),
        "gyro_bridged": inputs.gyro_bridged,
        "acc_bridged": inputs.acc_bridged,
    }
    return diag


class VqfEngine(Engine):
    """``vqf``: VQF 9D online (6D when the log has no compass). Params: any VQF parameter."""

    name = "vqf"
    description = "VQF 9D online (vqf package), default parameters; 6D without a compass"
    causal = True
    parameters = VQF_PARAMETERS

    def __init__(
        self,
        profile=None,
        sample_interval_s: float | None = None,
        use_mag: bool = True,
        **vqf_params,
    ):
        super().__init__(
            profile, sample_interval_s=sample_interval_s, use_mag=use_mag, **vqf_params
        )
        self.vqf_params = vqf_params
        self.use_mag = use_mag
        self._inputs = InputState(sample_interval_s)
        self._vqf: VQF | None = None
        self._held: SampleBlock | None = None  # a lone first sample, until the interval is known

    def _update(self, block):
        if self._vqf is None:
            if self._held is not None:
                block = SampleBlock.concat([self._held, block])
                self._held = None
            if self._inputs.nominal_dt_s is None:
                if len(block) < 2:
                    self._held = block  # the sampling interval needs two samples
                    return EngineOutput.empty()
                self._inputs.nominal_dt_s = nominal_interval_s(block.time_s)
            self._vqf = VQF(self._inputs.nominal_dt_s, **self.vqf_params)
        inputs = self._inputs.prepare(block)
        gyr, acc, mag = _vqf_arrays(inputs, self._inputs.nominal_dt_s)
        if self.use_mag:
            out = self._vqf.updateBatch(gyr, acc, mag)
            quat = out["quat9D"]
        else:
            out = self._vqf.updateBatch(gyr, acc)
            quat = out["quat6D"]
        return EngineOutput(
            np.asarray(quat, dtype=float), _diagnostics(inputs, out, self.use_mag), inputs=inputs
        )

    def finish(self):
        if self._held is not None and self._vqf is None:
            held, self._held = self._held, None
            self._inputs.nominal_dt_s = self._inputs.nominal_dt_s or 0.004
            return self._update(held)
        return EngineOutput.empty()

    def get_state(self):
        return {
            "inputs": self._inputs.to_dict(),
            "held": block_to_state(self._held),
            "vqf": None if self._vqf is None else to_jsonable(self._vqf.state),
        }

    def set_state(self, state):
        self._inputs = InputState.from_dict(state["inputs"])
        self._held = block_from_state(state.get("held"))
        self._vqf = None
        if state.get("vqf") is not None:
            self._vqf = VQF(self._inputs.nominal_dt_s, **self.vqf_params)
            vqf_state = {
                k: (np.asarray(v, dtype=float) if isinstance(v, list) else v)
                for k, v in state["vqf"].items()
            }
            self._vqf.state = vqf_state


class _WholeRecordingEngine(Engine):
    """Base of offline engines: collects every block, computes on ``finish()``."""

    causal = False

    def __init__(self, profile=None, **params):
        super().__init__(profile, **params)
        self._blocks: list[SampleBlock] = []

    @property
    def lookahead_samples(self) -> int:
        return 2**62

    def _update(self, block):
        self._blocks.append(block)
        return EngineOutput.empty()

    def finish(self):
        block = SampleBlock.concat(self._blocks)
        self._blocks = []
        if len(block) == 0:
            return EngineOutput.empty()
        return self._compute(block)

    def _compute(self, block: SampleBlock) -> EngineOutput:
        raise NotImplementedError

    def get_state(self):
        # The state of an offline engine is the recording it has been given so far.
        return {"recording": block_to_state(SampleBlock.concat(self._blocks))}

    def set_state(self, state):
        block = block_from_state(state.get("recording"))
        self._blocks = [] if block is None else [block]


def run_offline_vqf(
    inputs, ts_s: float, use_mag: bool, params: dict | None = None
) -> tuple[np.ndarray, dict]:
    """offlineVQF on prepared inputs → (quat (n, 4), raw output dict)."""
    gyr, acc, mag = _vqf_arrays(inputs, ts_s)
    out = offlineVQF(gyr, acc, mag if use_mag else None, ts_s, dict(params or {}))
    quat = out["quat9D"] if use_mag else out["quat6D"]
    return np.asarray(quat, dtype=float), out


class OfflineVqfEngine(_WholeRecordingEngine):
    """``vqf-offline``: the package's offline VQF (non-causal bias and filter passes)."""

    name = "vqf-offline"
    description = "offline VQF (vqf package), default parameters, whole recording (non-causal)"
    parameters = VQF_PARAMETERS

    def __init__(self, profile=None, use_mag: bool = True, **vqf_params):
        super().__init__(profile, use_mag=use_mag, **vqf_params)
        self.use_mag = use_mag
        self.vqf_params = vqf_params

    def _compute(self, block):
        inputs = InputState().prepare(block)
        use_mag = self.use_mag and bool(inputs.mag_ok.any())
        quat, out = run_offline_vqf(
            inputs, nominal_interval_s(block.time_s), use_mag, self.vqf_params
        )
        return EngineOutput(quat, _diagnostics(inputs, out, use_mag), inputs=inputs)
