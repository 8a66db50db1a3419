"""The INS on a live stream: the filter run causally (no smoother), and the mounting classifier
on the samples seen so far.

    pipeline = LiveInsPipeline(profile=None, detector="foot", interval_s=0.004)
    for block in stream: results = pipeline.process(block)   # every sample, from the past only
    watcher = LiveMountingWatcher()
    change = watcher.feed(block)      # None, or what the classifier now takes the stream for

**LiveInsPipeline** has the interface of ``imuscope.core.motion.pipeline.LivePipeline`` (``process``, ``flush``,
``reset_position``). The filter (``imuscope.core.ins.filter.forward``) has no streaming entry point yet, so
the samples since the last *cut* are filtered again on each call and only the new ones are
released; each result still depends on the past alone (the filter is causal and deterministic).
A cut is made at a detected rest (the velocity is zero there, so the filter can start again from
the attitude, gyro bias and position it had, its position variance carried over), or after
``MAX_RUN_S`` without one (with a warning: nothing bounds the velocity). The zero-velocity
detector is a causal threshold preset (``hand`` or ``foot``: imuscope.core.motion.zupt); the offline ``auto``
choice's SHOE detector needs a centred window. No compass update (a live heading from the
compass alone is the next step). The seam: :meth:`LiveInsPipeline._filter_run` is the one place
to call a streaming filter when ``imuscope.core.ins.filter`` gets one.

**LiveMountingWatcher** feeds the streaming classifier (``imuscope.core.ins.live_mounting``: the newest
window classified every few seconds, a change of mind confirmed) and reports its news: the first
decision, and any change of mind; nothing otherwise.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.fusion.inputs import InputState
from imuscope.core.calibration.apply import apply_profile, normalize_profile
from imuscope.core.logs.results import Results
from imuscope.core.samples import SampleBlock
from imuscope.core.motion.zupt import (
    ZUPT_PRESETS,
    StationaryDetector,
    ZuptParams,
    parse_detector_spec,
)

MAX_RUN_S = 30.0
MIN_CUT_SAMPLES = (
    25  # a cut needs this many samples since the last one (a rest is many samples long)
)
INS_KINDS = ("foot-mounted walk",)
"""Kinds of log the live INS suits (``imuscope.core.ins.auto`` sends the others to the attitude engines)."""


def live_detector(kind: str | None) -> str:
    """The causal detector preset for a stream taken for ``kind``."""
    return "foot" if kind == "foot-mounted walk" else "hand"


class LiveInsPipeline:
    """The INS filter, causal, block by block (module docstring)."""

    causal = True

    def __init__(
        self, profile=None, detector: str = "foot", interval_s: float | None = None, **ins_params
    ):
        from imuscope.core.ins.parameters import INS_PARAMETERS

        name, values = parse_detector_spec(detector)
        if name not in ZUPT_PRESETS:
            raise ValueError(f"the live INS needs a causal detector (hand, foot), not {detector!r}")
        self.profile = normalize_profile(profile)
        self.detector_spec = detector
        self.params = ZuptParams(**{**ZUPT_PRESETS[name].to_dict(), **values})
        self.interval_s = interval_s
        self.ins_values = {p.name: p.default for p in INS_PARAMETERS} | ins_params
        self.warnings: list[str] = []
        self.engine = self  # the live view and the status line read ``pipeline.engine.spec``
        self.spec = f"ins (live, causal; {detector} detector)"
        self.name = "ins"
        self._origin = np.zeros(3)
        self.last_sd_m: np.ndarray | None = None
        self._start_over()

    def _start_over(self) -> None:
        self._inputs = InputState(self.interval_s)
        self._detector = StationaryDetector(self.params)
        self._run = None  # dict of arrays since the last cut
        self._rot = None  # (3, 3) sensor→ENU at the cut
        self._gyro_bias = np.zeros(3)
        self._pos = self._origin.copy()
        self._pos_var = np.zeros(3)

    # --- the interface of imuscope.core.motion.pipeline.LivePipeline ------------------------------------------
    def process(self, block: SampleBlock) -> Results:
        if len(block) == 0:
            return Results.empty()
        block = apply_profile(block, self.profile)
        inputs = self._inputs.prepare(block, need_mag=False)
        interval = self._inputs.nominal_dt_s
        still = self._detector.detect(inputs.acc_g, inputs.gyro_dps, interval)
        new = {
            "time_s": np.asarray(inputs.time_s, float),
            "acc": np.asarray(inputs.acc_mps2, float),
            "gyro": np.asarray(inputs.gyro_radps, float),
            "dt": np.asarray(inputs.dt_s, float),
            "still": still,
        }
        if self._rot is None:
            from imuscope.core.ins.engine import initial_attitude

            first = slice(0, max(1, int(round(0.2 / max(interval, 1e-3)))))
            field = (
                np.where(block.mag_valid[:, None], block.mag_gauss, np.nan)[first]
                if block.has_sensor("mag")
                else None
            )
            known = None if field is None else field[np.isfinite(field).all(axis=1)]
            # the heading from the compass at the start when it is there (else an arbitrary one)
            self._rot = initial_attitude(
                new["acc"][first], known if known is not None and len(known) else None
            )
            new["dt"] = new["dt"].copy()
            new["dt"][0] = 0.0
        fresh = len(new["time_s"])
        self._run = (
            new
            if self._run is None
            else {k: np.concatenate([self._run[k], v]) for k, v in new.items()}
        )
        results = self._release(fresh)
        self._cut_if_resting(interval)
        return results

    def flush(self) -> Results:
        return Results.empty()

    def reset_position(self, position_m=None) -> None:
        """The position starts again from the origin (or ``position_m``), its variance from zero."""
        self._origin = (
            np.zeros(3) if position_m is None else np.asarray(position_m, dtype=float).copy()
        )
        self._pos, self._pos_var = self._origin.copy(), np.zeros(3)

    def get_state(self) -> dict:
        return {}

    # --- the filter -------------------------------------------------------------------------
    def _filter_run(self):
        """The forward filter over the samples since the last cut (the seam for a streaming one)."""
        from imuscope.core.ins.filter import forward
        from imuscope.core.ins.noise import filter_noise

        run = self._run
        noise = filter_noise(
            self.ins_values,
            self.profile,
            gyro_calibrated=self.profile.get("gyro_offsets_dps") is not None,
            heading=False,
            level=False,
        )
        dt = run["dt"].copy()
        dt[0] = 0.0  # the cut's sample is where the filter starts
        return forward(
            run["acc"],
            run["gyro"],
            dt,
            run["still"],
            run["still"],
            noise,
            self._rot,
            gyro_bias0=self._gyro_bias,
        )

    def _release(self, fresh: int) -> Results:
        from imuscope.core.ins.engine import rotation_to_quat
        from imuscope.core.ins.filter import GRAVITY_ENU

        run = self._filter_run()
        n = len(self._run["time_s"])
        good = len(run)
        if good < n:  # diverged: start again from rest at the next call, the samples flagged
            self.warnings.append(
                f"the live filter diverged at {self._run['time_s'][good]:.3f} s and started again"
            )
        rows = slice(n - fresh, n)
        pos, vel, rot, var = (
            np.zeros((fresh, 3)),
            np.zeros((fresh, 3)),
            np.tile(np.eye(3), (fresh, 1, 1)),
            np.full((fresh, 3), np.nan),
        )
        acc_bias, gyro_bias = np.zeros((fresh, 3)), np.zeros((fresh, 3))
        take = np.arange(rows.start, min(rows.stop, good))
        k = len(take)
        pos[:k], vel[:k], rot[:k] = run.pos[take] + self._pos, run.vel[take], run.rot[take]
        var[:k], acc_bias[:k], gyro_bias[:k] = (
            run.pos_var[take] + self._pos_var,
            run.acc_bias[take],
            run.gyro_bias[take],
        )
        if k < fresh:  # after a divergence: the last good state held
            last = max(good - 1, 0)
            pos[k:] = (run.pos[last] if good else 0.0) + self._pos
            rot[k:] = run.rot[last] if good else self._rot
        acc = self._run["acc"][rows]
        lin = np.einsum("nij,nj->ni", rot, acc - acc_bias) + GRAVITY_ENU
        diagnostics = {
            "pos_sd_m": np.sqrt(np.maximum(var, 0.0)),
            "gyro_bias_dps": np.degrees(gyro_bias),
            "mag_disturbed": np.zeros(fresh, bool),
            "acc_rejected": np.zeros(fresh, bool),
        }
        self._last = run
        self.last_sd_m = diagnostics["pos_sd_m"][
            -1
        ].copy()  # the newest σ (m ENU), for the live view
        time_s, still = self._run["time_s"][rows].copy(), np.asarray(self._run["still"][rows], bool)
        if good < n:
            self._restart_at_divergence(run, good)
        return Results(time_s, rotation_to_quat(rot), lin, vel, pos, still, diagnostics)

    def _restart_at_divergence(self, run, good: int) -> None:
        if good:
            self._rot, self._gyro_bias = run.rot[good - 1], run.gyro_bias[good - 1]
            self._pos, self._pos_var = (
                run.pos[good - 1] + self._pos,
                run.pos_var[good - 1] + self._pos_var,
            )
        self._run = (
            {k: v[good + 1 :] for k, v in self._run.items()}
            if good + 1 < len(self._run["time_s"])
            else None
        )

    def _cut_if_resting(self, interval: float) -> None:
        """At a rest (or after MAX_RUN_S), the filter starts again from where it is."""
        if self._run is None:
            return
        n, run = len(self._run["time_s"]), self._last
        if len(run) < n or n < MIN_CUT_SAMPLES:
            return
        long_run = self._run["time_s"][-1] - self._run["time_s"][0] > MAX_RUN_S
        if not (self._run["still"][-1] or long_run):
            return
        if long_run and not self._run["still"][-1]:
            self.warnings.append(
                f"no rest for {MAX_RUN_S:g} s: the live filter started again in motion, its velocity "
                "from zero (nothing bounds an INS's velocity without rests)"
            )
        self._rot, self._gyro_bias = run.rot[-1].copy(), run.gyro_bias[-1].copy()
        self._pos, self._pos_var = run.pos[-1] + self._pos, run.pos_var[-1] + self._pos_var
        self._run = None


def classify_recent(block: SampleBlock) -> dict:
    """What the batch classifier (imuscope.core.ins.auto.classify) takes ``block`` for: {"kind", "reason", …}."""
    from imuscope.core.fusion.inputs import nominal_interval_s
    from imuscope.core.ins.auto import classify

    inputs = InputState(nominal_interval_s(block.time_s)).prepare(
        block, gyro_offsets_dps=None, need_mag=False
    )
    return classify(block, inputs)


class LiveMountingWatcher:
    """The streaming classifier (imuscope.core.ins.live_mounting.MountingClassifier: the newest window
    classified every few seconds, a change of mind confirmed) reduced to its news: ``feed``
    returns {"kind", "reason", "was": the kind before (None the first time), "seen_s"} when the
    kind changed, else None."""

    def __init__(self, params=None):
        from imuscope.core.ins.live_mounting import MountingClassifier

        self._classifier = MountingClassifier(params)
        self.kind: str | None = None  # the kind said last (None: not decided yet)

    def feed(self, block: SampleBlock) -> dict | None:
        from imuscope.core.ins.live_mounting import UNDECIDED

        if not len(block):
            return None
        decision = self._classifier.feed(block)
        if not decision.changed or decision.kind == UNDECIDED:
            return None
        change = {
            "kind": decision.kind,
            "reason": decision.reason,
            "was": self.kind,
            "seen_s": decision.seen_s,
        }
        self.kind = decision.kind
        return change
