"""The whole pipeline: calibration → engine → gravity removal → zero-velocity updates → position.

    results = process_block(block, engine="default", offline=False, zupt=True, profile=None)
    live = LivePipeline(engine="default", zupt=True, profile=None)
    for block in stream: results = live.process(block)     # causal; results may lag (seed engine)

World frame ENU throughout; see ``imuscope.core.logs.results.Results`` for the fields. ``process_block`` with
``offline=True`` uses the offline smoother (unless another engine is named) and the offline
zero-velocity correction (retrospective de-drift of each motion segment); live processing only
accepts causal engines.

An engine that estimates the motion itself (the INS, ``--engine ins``: imuscope.core.ins) hands over its
velocity, position, rest and position standard deviation (``EngineOutput.navigation``); they are
taken as they are (the sd as the ``pos_sd_m`` diagnostic: the results file's ``pos_sd_e_m``…
columns). With ``zupt=False`` its attitudes are integrated plainly, as any engine's.

A silence in the samples (longer than ``MAX_GAP_S``, or three intervals at slow data intervals:
``imuscope.core.timebase.silence_s``; the cable pulled out and plugged back, a burst of lost packets)
restarts the estimation in both: the attitude is found afresh from the sensors and
the velocity starts from rest, while the position carries on from where it was. Integrating the
last rate and acceleration across the silence instead would turn the gap into a wrong turn and a
runaway velocity.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.fusion import Engine, EngineOutput, get_engine
from imuscope.core.fusion.inputs import InputState, nominal_interval_s
from imuscope.core.calibration.apply import apply_profile, normalize_profile
from imuscope.core.motion.integration import TrapezoidIntegrator, linear_acceleration_enu
from imuscope.core.logs.results import Results
from imuscope.core.samples import SampleBlock
from imuscope.core.timebase import silence_s
from imuscope.core.motion.zupt import (
    CausalZupt,
    StationaryDetector,
    ZuptParams,
    offline_zupt_velocity,
)


def stream_segments(time_s: np.ndarray, max_gap_s: float | None = None) -> list[slice]:
    """The runs of samples without a silence longer than ``max_gap_s`` between neighbours
    (default: :func:`imuscope.core.timebase.silence_s` of the samples' nominal interval)."""
    time_s = np.asarray(time_s, dtype=float)
    if max_gap_s is None:
        max_gap_s = silence_s(nominal_interval_s(time_s)) if len(time_s) > 1 else silence_s(None)
    breaks = np.flatnonzero(np.diff(time_s) > max_gap_s) + 1
    edges = [0, *breaks.tolist(), len(time_s)]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:])]


def _engine(engine, profile, offline: bool, sample_interval_s: float | None = None) -> Engine:
    if isinstance(engine, Engine):
        return engine
    params = {} if sample_interval_s is None else {"sample_interval_s": sample_interval_s}
    return get_engine(engine, profile=profile, offline=offline, **params)


def _diagnostics(out: EngineOutput, n: int) -> dict:
    diag = dict(out.diagnostics)
    for key in ("mag_disturbed", "acc_rejected"):
        diag.setdefault(key, np.zeros(n, bool))
    diag.setdefault("gyro_bias_dps", np.full((n, 3), np.nan))
    return diag


CHUNK_SAMPLES = 65536  # stream_block hands a causal run's rows over in chunks of this many samples (4.4 min at 250 Hz)


def process_block(
    block: SampleBlock, engine="default", offline: bool = False, zupt: bool = True, profile=None
) -> Results:
    """Whole recording → Results (one row per input row). ``engine``: a name or an Engine."""
    parts = []
    stream_block(block, parts.append, engine, offline, zupt, profile, chunk_samples=None)
    return Results.concat(parts)


def stream_block(
    block: SampleBlock,
    on_rows,
    engine="default",
    offline: bool = False,
    zupt: bool = True,
    profile=None,
    chunk_samples: int | None = CHUNK_SAMPLES,
) -> None:
    """The rows of :func:`process_block`, handed to ``on_rows(results)`` in order as they are
    computed instead of returned, so that a writer can store them on another core meanwhile
    (``imuscope.core.logs.results_csv.ResultsCsvWriter``).

    A causal engine's rows come in chunks of ``chunk_samples``, through the streaming pipeline
    (``LivePipeline``: the same results as the batch one, to the last bits of float rounding).
    Offline (the smoother and the offline zero-velocity correction need the whole recording), or
    with ``chunk_samples=None``, each run between two silences comes whole.
    """
    profile_n = normalize_profile(profile)
    if len(block) == 0:
        return
    # A row with neither a gyroscope nor an accelerometer reading (a time stamp alone, as a merge
    # of two rates leaves) is no sample: bridging it would shift the nominal interval, the
    # detector's windows and the filters' steps (a 2.2 m path became 12.8 m). Such rows are left
    # out of the computation and given the results of the row before them (one row per input row).
    reading = block.gyro_valid | block.acc_valid
    if reading.any() and not reading.all():
        kept = np.flatnonzero(reading)
        on_rows = _RowsRestored(block.time_s, kept, on_rows)
        block = block.take(kept)
    eng = _engine(engine, profile_n, offline)
    chunked = chunk_samples is not None and not offline and eng.causal
    profiled = (
        block if chunked else apply_profile(block, profile_n)
    )  # the streaming pipeline applies it by chunk
    fresh = eng.get_state()
    position_m = np.zeros(3)
    segments = stream_segments(block.time_s)
    # runs of whole segments: with several, handed over together, each with every diagnostic any
    # of them has (an engine may treat runs differently: the INS hands a run it does not suit to
    # an attitude engine), so that a results file keeps its columns from row to row
    held = [] if not chunked and len(segments) > 1 else None
    for index, segment in enumerate(segments):
        if index:
            eng.set_state(fresh)  # after a silence: start over, as on a new attach
        if chunked:
            position_m = _stream_segment(
                block.take(segment), eng, zupt, profile_n, position_m, on_rows, chunk_samples
            )
        else:
            part = _process_segment(profiled.take(segment), eng, offline, zupt, profile_n)
            part.pos_m += position_m
            position_m = part.pos_m[-1].copy()
            on_rows(part) if held is None else held.append(part)
    for part in _same_diagnostics(held or []):
        on_rows(part)


def _same_diagnostics(parts: list[Results]) -> list[Results]:
    """``parts`` each given the diagnostics another has and it lacks: NaN for numbers (an empty
    cell in the results file: unknown), False for flags, in the other's shape per row."""
    shapes = {}
    for part in parts:
        for key, value in part.diagnostics.items():
            value = np.asarray(value)
            shapes.setdefault(key, (value.shape[1:], value.dtype))
    for part in parts:
        n = len(part)
        for key, (shape, dtype) in shapes.items():
            if key not in part.diagnostics:
                fill = False if dtype == bool else np.nan
                part.diagnostics[key] = np.full(
                    (n, *shape), fill, dtype=bool if dtype == bool else float
                )
    return parts


class _RowsRestored:
    """Hands on the results of the rows kept (``kept``: their indices among the block's rows),
    with each left-out row given the results of the kept row before it (the first kept row's
    for those before any) at its own time."""

    def __init__(self, time_s: np.ndarray, kept: np.ndarray, on_rows):
        self._time_s, self._on_rows, self._done = time_s, on_rows, 0
        # the kept row each row takes its results from
        self._source = np.maximum(
            np.searchsorted(kept, np.arange(len(time_s)), side="right") - 1, 0
        )
        self._count = len(kept)

    def __call__(self, part: Results) -> None:
        first = self._done
        self._done += len(part)
        rows = np.arange(
            np.searchsorted(self._source, first, side="left"),
            len(self._source)
            if self._done >= self._count
            else np.searchsorted(self._source, self._done, side="left"),
        )
        restored = part.take(self._source[rows] - first)
        restored.time_s = self._time_s[rows].copy()
        self._on_rows(restored)


def _stream_segment(
    raw: SampleBlock,
    eng: Engine,
    zupt: bool,
    profile_n: dict,
    position_m: np.ndarray,
    on_rows,
    chunk_samples: int,
) -> np.ndarray:
    """One run without a silence through the streaming pipeline, chunk by chunk (``raw``: before
    the profile, which the pipeline applies to each chunk); returns the position it ends at."""
    live = LivePipeline(
        eng, zupt=zupt, profile=profile_n, interval_s=nominal_interval_s(raw.time_s)
    )
    live.reset_position(position_m)
    for start, stop in chunk_bounds(len(raw), chunk_samples):
        position_m = _hand_over(live.process(raw[start:stop]), on_rows, position_m)
    return _hand_over(live.flush(), on_rows, position_m)  # what the engine still holds


SMALLEST_CHUNK = 4096


def chunk_bounds(n: int, chunk: int) -> list[tuple[int, int]]:
    """(start, stop) of ``n`` samples in chunks of ``chunk``, the last of them halved in turn down
    to ``SMALLEST_CHUNK``: whoever takes the rows on (a writer on another core) is then left with
    only a small chunk to finish once the last one is computed."""
    bounds, start, smallest = [], 0, min(chunk, SMALLEST_CHUNK)
    while start < n:
        left = n - start
        size = chunk if left > 2 * chunk else max(min(left, smallest), min(chunk, -(-left // 2)))
        bounds.append((start, min(n, start + size)))
        start += size
    return bounds


def _hand_over(part: Results, on_rows, position_m: np.ndarray) -> np.ndarray:
    if len(part):
        on_rows(part)
        return part.pos_m[-1].copy()
    return position_m


def _navigated(block: SampleBlock, out: EngineOutput) -> Results:
    """The results of an engine that estimated the motion itself (the INS): its velocity,
    position and rest as they are, the position's standard deviation as a diagnostic."""
    nav = out.navigation
    diagnostics = _diagnostics(out, len(block))
    if "pos_sd_m" in nav:
        diagnostics["pos_sd_m"] = nav["pos_sd_m"]
    return Results(
        block.time_s.copy(),
        out.quat,
        out.lin_acc_mps2,
        nav["vel_mps"],
        nav["pos_m"].copy(),
        np.asarray(nav["stationary"], bool),
        diagnostics,
    )


def motion_step(
    quat,
    lin_acc_mps2,
    acc_g,
    gyro_dps,
    dt_s,
    zupt: bool,
    detector: StationaryDetector,
    velocity: CausalZupt,
    position: TrapezoidIntegrator,
    interval_s: float,
):
    """The motion of a run of samples, after the engine: gravity removal, the stationary detector,
    the velocity reset at rest, the position — on the pipeline's state objects, which carry on
    from one call to the next (a stream's blocks, or a whole recording at once).

    quat (n, 4) w, x, y, z sensor → ENU; lin_acc_mps2 (n, 3) the engine's own gravity-free
    acceleration in ENU, or None to remove gravity here from ``quat`` and ``acc_g`` (n, 3, g);
    gyro_dps (n, 3); dt_s (n,) the step to each sample; interval_s the nominal one.
    Returns (lin_acc_mps2 (n, 3) m/s², stationary (n,) bool, velocity (n, 3) m/s, position (n, 3) m).
    """
    lin = lin_acc_mps2 if lin_acc_mps2 is not None else linear_acceleration_enu(quat, acc_g)
    stationary = detector.detect(acc_g, gyro_dps, interval_s) if zupt else np.zeros(len(dt_s), bool)
    vel = velocity.velocity_from(lin, dt_s, stationary)  # no rest without ZUPT: the plain integral
    return lin, stationary, vel, position.integrate(vel, dt_s)


def _process_segment(
    block: SampleBlock, eng: Engine, offline: bool, zupt: bool, profile_n: dict
) -> Results:
    n = len(block)
    out = eng.process(block)
    if out.navigation is not None and zupt:
        return _navigated(block, out)
    interval = nominal_interval_s(block.time_s)
    inputs = out.inputs  # the engine's own, when it kept them: the same Δt, gyro and accelerometer
    if inputs is None or len(inputs) != n:
        inputs = InputState(interval).prepare(block, need_mag=False)
    detector = StationaryDetector(ZuptParams.from_profile(profile_n), interval)
    lin, stationary, velocity, position = motion_step(
        out.quat,
        out.lin_acc_mps2,
        inputs.acc_g,
        inputs.gyro_dps,
        inputs.dt_s,
        zupt,
        detector,
        CausalZupt(),
        TrapezoidIntegrator(),
        interval,
    )
    if offline and zupt:  # each motion segment's drift removed from the causal velocity
        velocity = offline_zupt_velocity(
            lin, inputs.time_s, inputs.dt_s, stationary, causal_velocity=velocity
        )
        position = TrapezoidIntegrator().integrate(velocity, inputs.dt_s)
    return Results(
        block.time_s.copy(), out.quat, lin, velocity, position, stationary, _diagnostics(out, n)
    )


class LivePipeline:
    """Causal, streaming pipeline. ``process(block) -> Results`` for the samples the engine has
    released (all of them for engines without look-ahead); ``flush()`` releases the rest."""

    def __init__(
        self, engine="default", zupt: bool = True, profile=None, interval_s: float | None = None
    ):
        """``interval_s``: the stream's interval between samples when known (the device's data
        interval); otherwise it is taken from the samples (the shortest step seen)."""
        self.profile = normalize_profile(profile)
        self.interval_s = interval_s
        self.engine = _engine(engine, self.profile, offline=False, sample_interval_s=interval_s)
        if not self.engine.causal:
            raise ValueError(
                f"engine {self.engine.name!r} needs the whole recording; use process_block(offline=True)"
            )
        self.zupt = zupt
        self.params = ZuptParams.from_profile(self.profile)
        self._fresh_engine_state = self.engine.get_state()
        self._position = TrapezoidIntegrator()
        self._last_time_s: float | None = None
        self._shortest_step_s: float | None = None
        self._start_over()

    def _start_over(self) -> None:
        """Forget the attitude and the velocity (a new stream, or one after a silence); keep the position."""
        self._inputs = InputState(self.interval_s)
        self._detector = StationaryDetector(self.params)
        self._velocity = CausalZupt()
        self._position.last_value = np.zeros(3)  # the velocity the next step starts from
        self._pending = (
            None  # dict of arrays: time_s, dt_s, acc_g, gyro_dps (samples not yet released)
        )

    def _append_pending(self, inputs):
        new = {
            "time_s": inputs.time_s,
            "dt_s": inputs.dt_s,
            "acc_g": inputs.acc_g,
            "gyro_dps": inputs.gyro_dps,
        }
        if self._pending is None or len(self._pending["time_s"]) == 0:
            self._pending = new  # nothing held back: no copy of the block
        else:
            self._pending = {k: np.concatenate([self._pending[k], new[k]]) for k in new}

    def process(self, block: SampleBlock) -> Results:
        if len(block) == 0:
            return Results.empty()
        if self.interval_s is None:
            self._note_steps(block.time_s)
        silence = silence_s(
            self.interval_s if self.interval_s is not None else self._shortest_step_s
        )
        gap_before = self._last_time_s is not None and block.time_s[0] - self._last_time_s > silence
        self._last_time_s = float(block.time_s[-1])
        parts = [
            self._process_run(block.take(segment), restart=index > 0 or gap_before)
            for index, segment in enumerate(stream_segments(block.time_s, silence))
        ]
        return parts[0] if len(parts) == 1 else Results.concat(parts)

    def _note_steps(self, time_s: np.ndarray) -> None:
        """Keep the shortest positive step between samples seen so far (s): the stream's interval
        when none was given, whether blocks hold many samples or one event each."""
        steps = np.diff(time_s if self._last_time_s is None else np.r_[self._last_time_s, time_s])
        steps = steps[steps > 0]
        if len(steps):
            shortest = float(steps.min())
            self._shortest_step_s = (
                shortest if self._shortest_step_s is None else min(self._shortest_step_s, shortest)
            )

    def _process_run(self, block: SampleBlock, restart: bool) -> Results:
        released = []
        if restart:
            released.append(self.flush())  # what the engine still holds belongs before the silence
            self.engine.set_state(self._fresh_engine_state)
            self._start_over()
        block = apply_profile(block, self.profile)
        out = self.engine.update(block)
        if out.inputs is not None and len(out.inputs) == len(block):
            self._inputs.follow(out.inputs)  # the engine's own: the same Δt, gyro and accelerometer
            self._append_pending(out.inputs)
        else:
            self._append_pending(self._inputs.prepare(block, need_mag=False))
        released.append(self._finish_rows(out))
        return Results.concat(released)

    def flush(self) -> Results:
        return self._finish_rows(self.engine.finish())

    def _finish_rows(self, out: EngineOutput) -> Results:
        k = len(out)
        if k == 0:
            return Results.empty()
        rows = {name: v[:k] for name, v in self._pending.items()}
        self._pending = {name: v[k:] for name, v in self._pending.items()}
        lin, stationary, velocity, position = motion_step(
            out.quat,
            out.lin_acc_mps2,
            rows["acc_g"],
            rows["gyro_dps"],
            rows["dt_s"],
            self.zupt,
            self._detector,
            self._velocity,
            self._position,
            self._inputs.nominal_dt_s,
        )
        return Results(
            rows["time_s"].copy(),
            out.quat,
            lin,
            velocity,
            position,
            stationary,
            _diagnostics(out, k),
        )

    def reset_position(self, position_m=None) -> None:
        """Put the indicated position back to the origin (or ``position_m``) and stop the velocity."""
        self._position.total = (
            np.zeros(3) if position_m is None else np.asarray(position_m, dtype=float).copy()
        )
        self._velocity.velocity = np.zeros(3)
        self._position.last_value = np.zeros(3)  # the velocity the next step starts from

    def get_state(self) -> dict:
        pending = (
            None if self._pending is None else {k: v.tolist() for k, v in self._pending.items()}
        )
        return {
            "engine": self.engine.get_state(),
            "inputs": self._inputs.to_dict(),
            "last_time_s": self._last_time_s,
            "shortest_step_s": self._shortest_step_s,
            "detector": self._detector.get_state(),
            "velocity": self._velocity.get_state(),
            "position": self._position.get_state(),
            "pending": pending,
        }

    def set_state(self, state: dict) -> None:
        self.engine.set_state(state["engine"])
        self._inputs = InputState.from_dict(state["inputs"])
        self._last_time_s = state.get("last_time_s")
        self._shortest_step_s = state.get("shortest_step_s")
        self._detector.set_state(state["detector"])
        self._velocity.set_state(state["velocity"])
        self._position.set_state(state["position"])
        p = state["pending"]
        if p is None:
            self._pending = None
        else:
            self._pending = {
                k: np.asarray(v, dtype=float).reshape(
                    (-1, 3) if k in ("acc_g", "gyro_dps") else (-1,)
                )
                for k, v in p.items()
            }


class ReleasedSamples:
    """Pairs each sample with its result. An engine with look-ahead releases results after the
    samples arrive; ``pair(block, results)`` returns the samples the results are for, keeping the
    rest until their results come. ``forget()`` when the pipeline is replaced."""

    def __init__(self):
        self._unreleased: SampleBlock | None = None

    def forget(self) -> None:
        self._unreleased = None

    def pair(self, block: SampleBlock, results: Results) -> SampleBlock:
        if self._unreleased is not None and len(self._unreleased):
            block = SampleBlock.concat([self._unreleased, block])
        released = len(results)
        if released < len(block):
            self._unreleased, block = (
                block.take(slice(released, len(block))),
                block.take(slice(0, released)),
            )
        else:
            self._unreleased = None
        return block
