"""imuscope's own engine choices: the default online engine and the offline smoother.

Both are built on VQF (Laidig & Seel 2023), the strongest peer on BROAD, with one change each,
chosen on the 14 BROAD trials in ``../shared/data/broad`` (``benchmarks/bench_orientation_broad.py``):

- ``tuned`` (default online): VQF with the magnetometer time constant ``tauMag`` = 20 s instead of
  9 s. Heading error dominates BROAD's score and mostly comes from the compass (noise, local
  disturbances that pass the rejection tests); VQF's gyro bias estimation keeps heading stable
  enough between corrections to afford twice the time constant. Mean total RMSE 2.19° vs 2.54°.
- ``smooth`` (default offline, ``--offline``): offline VQF (non-causal bias estimation and
  forward-backward filtering of the inclination and heading corrections) with ``tauMag`` = 40 s:
  being non-causal, it can average the compass over a much longer window without lag. 1.67° vs
  offline VQF's 2.02° (0.83×). We also tried combining a time-reversed pass with the forward pass
  (the classic forward–backward smoother): it scored worse (1.83–1.96°), because a pass started at
  a trial's end begins without the rest phase VQF uses to settle its bias. A zero-phase
  re-smoothing of the heading offset on top of offline VQF's 6D attitude, with our own norm/dip
  gating, won on a few trials but lost badly on the attached-magnet trial (VQF's disturbance
  rejection is the better gate), so it is not used.
"""

from __future__ import annotations

from core.fusion.base import EngineOutput
from core.fusion.compass_lag import CompassLag, bridge_compass_gaps, measure_compass_lag, undelay_compass
from core.fusion.inputs import InputState, nominal_interval_s
from core.fusion.parameters import Parameter
from core.fusion.profile import normalize_profile
from core.fusion.vqf_engines import OfflineVqfEngine, VqfEngine, _diagnostics, run_offline_vqf, vqf_parameters

TUNED_TAU_MAG_S = 20.0
SMOOTH_TAU_MAG_S = 20.0


class TunedEngine(VqfEngine):
    name = "tuned"
    description = f"default online: VQF with tauMag {TUNED_TAU_MAG_S:g} s (tuned on BROAD; best online here)"
    parameters = vqf_parameters(TUNED_TAU_MAG_S)

    def __init__(self, profile=None, **params):
        params.setdefault("tauMag", TUNED_TAU_MAG_S)
        super().__init__(profile, **params)


COMPASS_LAG_PARAMETERS = (
    Parameter("compass_lag_auto", True, "", "pair each compass reading with the sample it belongs to: its "
              "delay behind the gyro from the profile's calibration, else measured on the recording"),
    Parameter("compass_lag_samples", 0.0, "samples", "the compass's delay when compass_lag_auto is off "
              "(0: each reading fused with the sample it arrives with)", 0.0, 100.0),
)


def calibrated_compass_lag(profile, nominal_dt_s: float) -> CompassLag | None:
    """The profile's calibrated compass delay, samples of this recording (None: not calibrated)."""
    p = normalize_profile(profile)
    if "compass_latency_samples" in p:
        return CompassLag(max(0.0, p["compass_latency_samples"]), "profile")
    if "compass_latency_ms" in p:
        interval_ms = p.get("data_interval_ms", nominal_dt_s * 1000.0)
        return CompassLag(max(0.0, p["compass_latency_ms"] / max(interval_ms, 1e-9)), "profile")
    return None


class SmoothEngine(OfflineVqfEngine):
    """``smooth``: offline VQF on the compass readings put back in step with the gyro, tauMag 20 s.

    ``compass_lag`` (a :class:`CompassLag`) tells, after a run, which delay was taken out and why."""

    name = "smooth"
    description = (f"default offline: non-causal VQF smoother, compass delay taken out, tauMag {SMOOTH_TAU_MAG_S:g} s, "
                   "whole recording")
    parameters = vqf_parameters(SMOOTH_TAU_MAG_S) + COMPASS_LAG_PARAMETERS

    def __init__(self, profile=None, compass_lag_auto: bool = True, compass_lag_samples: float = 0.0, **params):
        params.setdefault("tauMag", SMOOTH_TAU_MAG_S)
        super().__init__(profile, **params)
        self.params.update(compass_lag_auto=compass_lag_auto, compass_lag_samples=compass_lag_samples)
        self.compass_lag: CompassLag | None = None

    def _compass_lag(self, inputs, nominal_dt_s: float) -> CompassLag:
        if not self.params["compass_lag_auto"]:
            lag = self.params["compass_lag_samples"]
            return CompassLag(lag, "set") if lag > 0 else CompassLag(0.0, "none", "compass_lag_auto is off")
        return calibrated_compass_lag(self.profile, nominal_dt_s) or measure_compass_lag(inputs, nominal_dt_s)

    def _compute(self, block):
        inputs = InputState().prepare(block)
        use_mag = self.use_mag and bool(inputs.mag_ok.any())
        nominal_dt_s = nominal_interval_s(block.time_s)
        fused = inputs
        self.compass_lag = CompassLag(0.0, "none", "no compass readings")
        if use_mag:
            self.compass_lag = self._compass_lag(inputs, nominal_dt_s)
            fused = undelay_compass(bridge_compass_gaps(inputs), self.compass_lag.samples)
            use_mag = bool(fused.mag_ok.any())
        quat, out = run_offline_vqf(fused, nominal_dt_s, use_mag, self.vqf_params)
        # the pipeline gets the inputs as recorded; the flags are VQF's on the readings it fused
        return EngineOutput(quat, _diagnostics(fused, out, use_mag), inputs=inputs)
