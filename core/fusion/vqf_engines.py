"""VQF (Laidig & Seel 2023) through the ``vqf`` package: online, and offline as a building block.

VQF outputs the attitude of the sensor in an ENU-based frame (x East, y North, z Up), w-first,
sensor→earth — the same convention as imuscope and as BROAD's ``opt_quat`` (checked by the BROAD
benchmark and ``tests/test_fusion_engines.py``).

Real per-sample Δt: VQF works with one fixed gyro sampling time ``gyrTs``. We construct it with
the log's nominal interval and scale each gyro sample by Δt/Ts, so the strapdown integration
(rate × Ts) integrates exactly rate × Δt. A repeated timestamp (Δt = 0) then adds no rotation.
Missing compass samples are fed as the zero vector, which VQF skips (6D update for that sample).
"""

from __future__ import annotations

import numpy as np
from vqf import VQF, offlineVQF

from core.fusion.base import Engine, EngineOutput, to_jsonable
from core.fusion.inputs import InputState, nominal_interval_s
from core.samples import SampleBlock


def _vqf_arrays(inputs, ts_s: float):
    scale = (inputs.dt_s / ts_s)[:, None]
    gyr = np.ascontiguousarray(inputs.gyro_radps * scale)
    acc = np.ascontiguousarray(inputs.acc_mps2)
    mag = np.where(inputs.mag_ok[:, None], inputs.mag_microtesla, 0.0)
    return gyr, acc, np.ascontiguousarray(mag)


def _diagnostics(inputs, out: dict, use_mag: bool) -> dict:
    n = len(inputs)
    diag = {
        "gyro_bias_dps": np.rad2deg(np.asarray(out["bias"], dtype=float).reshape(n, 3)),
        "rest_detected": np.asarray(out["restDetected"], dtype=bool).reshape(n),
        "mag_disturbed": (np.asarray(out["magDistDetected"], dtype=bool).reshape(n) if use_mag and "magDistDetected" in out
                          else np.zeros(n, bool)),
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

    def __init__(self, profile=None, sample_interval_s: float | None = None, use_mag: bool = True, **vqf_params):
        super().__init__(profile, sample_interval_s=sample_interval_s, use_mag=use_mag, **vqf_params)
        self.vqf_params = vqf_params
        self.use_mag = use_mag
        self._inputs = InputState(sample_interval_s)
        self._vqf: VQF | None = None

    def _ensure(self, block: SampleBlock):
        if self._vqf is None:
            if self._inputs.nominal_dt_s is None:
                self._inputs.nominal_dt_s = nominal_interval_s(block.time_s)
            self._vqf = VQF(self._inputs.nominal_dt_s, **self.vqf_params)

    def _update(self, block):
        self._ensure(block)
        inputs = self._inputs.prepare(block)
        gyr, acc, mag = _vqf_arrays(inputs, self._inputs.nominal_dt_s)
        if self.use_mag:
            out = self._vqf.updateBatch(gyr, acc, mag)
            quat = out["quat9D"]
        else:
            out = self._vqf.updateBatch(gyr, acc)
            quat = out["quat6D"]
        return EngineOutput(np.asarray(quat, dtype=float), _diagnostics(inputs, out, self.use_mag))

    def get_state(self):
        return {"inputs": self._inputs.to_dict(),
                "vqf": None if self._vqf is None else to_jsonable(self._vqf.state)}

    def set_state(self, state):
        self._inputs = InputState.from_dict(state["inputs"])
        self._vqf = None
        if state.get("vqf") is not None:
            self._vqf = VQF(self._inputs.nominal_dt_s, **self.vqf_params)
            vqf_state = {k: (np.asarray(v, dtype=float) if isinstance(v, list) else v) for k, v in state["vqf"].items()}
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
        block = SampleBlock.concat(self._blocks)
        return {"time_s": block.time_s.tolist(), "acc_g": block.acc_g.tolist(), "gyro_dps": block.gyro_dps.tolist(),
                "mag_gauss": np.where(np.isfinite(block.mag_gauss), block.mag_gauss, None).tolist(),
                "acc_valid": block.acc_valid.tolist(), "gyro_valid": block.gyro_valid.tolist(),
                "mag_valid": block.mag_valid.tolist()}

    def set_state(self, state):
        if not state["time_s"]:
            self._blocks = []
            return
        mag = np.array(state["mag_gauss"], dtype=float)
        self._blocks = [SampleBlock(time_s=state["time_s"], acc_g=state["acc_g"], gyro_dps=state["gyro_dps"], mag_gauss=mag,
                                    acc_valid=state["acc_valid"], gyro_valid=state["gyro_valid"], mag_valid=state["mag_valid"])]


def run_offline_vqf(inputs, ts_s: float, use_mag: bool, params: dict | None = None) -> tuple[np.ndarray, dict]:
    """offlineVQF on prepared inputs → (quat (n, 4), raw output dict)."""
    gyr, acc, mag = _vqf_arrays(inputs, ts_s)
    out = offlineVQF(gyr, acc, mag if use_mag else None, ts_s, dict(params or {}))
    quat = out["quat9D"] if use_mag else out["quat6D"]
    return np.asarray(quat, dtype=float), out


class OfflineVqfEngine(_WholeRecordingEngine):
    """``vqf-offline``: the package's offline VQF (non-causal bias and filter passes)."""

    name = "vqf-offline"
    description = "offline VQF (vqf package), default parameters, whole recording (non-causal)"

    def __init__(self, profile=None, use_mag: bool = True, **vqf_params):
        super().__init__(profile, use_mag=use_mag, **vqf_params)
        self.use_mag = use_mag
        self.vqf_params = vqf_params

    def _compute(self, block):
        inputs = InputState().prepare(block)
        use_mag = self.use_mag and bool(inputs.mag_ok.any())
        quat, out = run_offline_vqf(inputs, nominal_interval_s(block.time_s), use_mag, self.vqf_params)
        return EngineOutput(quat, _diagnostics(inputs, out, use_mag))
