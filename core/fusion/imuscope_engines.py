"""imuscope's own engine choices: the default online engine and the offline smoother.

Both are built on VQF (Laidig & Seel 2023), the strongest peer on BROAD, with one change each,
chosen on the 14 BROAD trials in ``../shared/data/broad`` (``benchmarks/bench_orientation_broad.py``):

- ``tuned`` (default online): VQF with the magnetometer time constant ``tauMag`` = 20 s instead of
  9 s. Heading error dominates BROAD's score and mostly comes from the compass (noise, local
  disturbances that pass the rejection tests); VQF's gyro bias estimation keeps heading stable
  enough between corrections to afford twice the time constant. Mean total RMSE 2.19° vs 2.54°.
- ``smooth`` (default offline, ``--offline``): offline VQF (non-causal bias estimation and
  forward-backward filtering of the inclination and heading corrections) on the compass readings
  put back in step with the gyro (``imuscope.core.fusion.compass_lag``): the compass's delay behind the
  gyro, from the profile's calibration or measured on the recording itself (BROAD's IMU: 3.0–3.3
  samples in every trial, 11 ms; the 1056: 12 ms), is taken out, and dropouts of up to 0.1 s are
  bridged. ``tauMag`` = 20 s, chosen by leave-one-out over the BROAD trials together with the
  delay correction on or off (``benchmarks/bench_tuning_cv.py``: every fold picks 20 s with the
  correction on; held out 1.52° against offline VQF's 2.02°, 0.75×). The former ``tauMag`` 40 s
  was partly making up for the delay: a 11 ms late compass at 300 °/s is 3° off in every
  reading, which only a long average hides. Tried and not used: a time-reversed pass combined
  with the forward one (1.83–1.96°: a pass started at a trial's end begins without the rest
  phase VQF settles its bias in); a zero-phase re-smoothing of the heading offset with our own
  norm/dip gating (lost badly on the attached-magnet trial); a hard-iron offset fitted on the
  recording through the attitude (worse on 13 of 14 trials: the trials' compasses are
  calibrated, the heading errors left are not a hard iron); VQF's other parameters (each halved
  and doubled: none moves the mean by more than 0.05°, except the disturbance thresholds, which
  only lose).
"""

from __future__ import annotations

from imuscope.core.fusion.base import EngineOutput
from imuscope.core.fusion.compass_lag import (
    CompassLag,
    bridge_compass_gaps,
    measure_compass_lag,
    undelay_compass,
)
from imuscope.core.fusion.inputs import InputState, nominal_interval_s
from imuscope.core.params import Parameter
from imuscope.core.calibration.apply import normalize_profile
from imuscope.core.fusion.vqf_engines import (
    OfflineVqfEngine,
    VqfEngine,
    _diagnostics,
    run_offline_vqf,
    vqf_parameters,
)

TUNED_TAU_MAG_S = 20.0
SMOOTH_TAU_MAG_S = 20.0


class TunedEngine(VqfEngine):
    name = "tuned"
    description = (
        f"default online: VQF with tauMag {TUNED_TAU_MAG_S:g} s (tuned on BROAD; best online here)"
    )
    parameters = vqf_parameters(TUNED_TAU_MAG_S)

    def __init__(self, profile=None, **params):
        params.setdefault("tauMag", TUNED_TAU_MAG_S)
        super().__init__(profile, **params)


COMPASS_LAG_PARAMETERS = (
    Parameter(
        "compass_lag_auto",
        True,
        "",
        "pair each compass reading with the sample it belongs to: its "
        "delay behind the gyro from the profile's calibration, else measured on the recording",
    ),
    Parameter(
        "compass_lag_samples",
        0.0,
        "samples",
        "the compass's delay when compass_lag_auto is off "
        "(0: each reading fused with the sample it arrives with)",
        0.0,
        100.0,
    ),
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
    """``smooth``: offline VQF on the compass readings put back in step with the gyro (dropouts up to
    0.1 s bridged), tauMag 20 s.

    ``compass_lag`` (a :class:`CompassLag`) tells, after a run, which delay was taken out and why."""

    name = "smooth"
    description = (
        f"default offline: non-causal VQF smoother, compass delay taken out, tauMag {SMOOTH_TAU_MAG_S:g} s, "
        "whole recording"
    )
    parameters = vqf_parameters(SMOOTH_TAU_MAG_S) + COMPASS_LAG_PARAMETERS

    def __init__(
        self,
        profile=None,
        compass_lag_auto: bool = True,
        compass_lag_samples: float = 0.0,
        **params,
    ):
        params.setdefault("tauMag", SMOOTH_TAU_MAG_S)
        super().__init__(profile, **params)
        self.params.update(
            compass_lag_auto=compass_lag_auto, compass_lag_samples=compass_lag_samples
        )
        self.compass_lag: CompassLag | None = None

    def _compass_lag(self, inputs, nominal_dt_s: float) -> CompassLag:
        if not self.params["compass_lag_auto"]:
            lag = self.params["compass_lag_samples"]
            return (
                CompassLag(lag, "set")
                if lag > 0
                else CompassLag(0.0, "none", "compass_lag_auto is off")
            )
        return calibrated_compass_lag(self.profile, nominal_dt_s) or measure_compass_lag(
            inputs, nominal_dt_s
        )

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
