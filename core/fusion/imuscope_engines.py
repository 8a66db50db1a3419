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

from core.fusion.vqf_engines import OfflineVqfEngine, VqfEngine, vqf_parameters

TUNED_TAU_MAG_S = 20.0
SMOOTH_TAU_MAG_S = 40.0


class TunedEngine(VqfEngine):
    name = "tuned"
    description = f"default online: VQF with tauMag {TUNED_TAU_MAG_S:g} s (tuned on BROAD; best online here)"
    parameters = vqf_parameters(TUNED_TAU_MAG_S)

    def __init__(self, profile=None, **params):
        params.setdefault("tauMag", TUNED_TAU_MAG_S)
        super().__init__(profile, **params)


class SmoothEngine(OfflineVqfEngine):
    name = "smooth"
    description = f"default offline: non-causal VQF smoother, tauMag {SMOOTH_TAU_MAG_S:g} s, whole recording"
    parameters = vqf_parameters(SMOOTH_TAU_MAG_S)

    def __init__(self, profile=None, **params):
        params.setdefault("tauMag", SMOOTH_TAU_MAG_S)
        super().__init__(profile, **params)
