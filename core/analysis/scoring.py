"""Every engine on one log, scored: what ``imuscope score`` prints.

For a log with a reference (a simulator recording's truth, BROAD's optical motion capture) each
engine's attitude gets the BROAD benchmark's total / heading / inclination RMSE (over the moving
samples when the log marks them, ``imuscope.core.analysis.truth``) and its position the error against the
reference moved to start where the estimate starts. Every log, with a reference or without, gets
the trajectory's summary (``imuscope.core.motion.distance``: path, how far from its start it ended) and the
speed of the whole pipeline, in samples per CPU second.

Causal engines run as they would live; an engine that needs the whole recording runs offline,
and so does every engine with ``offline=True`` (the retrospective zero-velocity correction).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace
from typing import Callable

import numpy as np

from imuscope.core.fusion import ENGINES, get_engine
from imuscope.core.fusion.registry import split_spec_list, sweep_specs
from imuscope.core.motion.pipeline import process_block
from imuscope.core.samples import SampleBlock
from imuscope.core.motion.distance import TrajectorySummary, summarise_trajectory
from imuscope.core.analysis.truth import (
    has_reference_attitude,
    has_reference_position,
    truth_scores,
)
from imuscope.core.motion.zupt import with_zupt_preset

NAN = float("nan")
WARM_UP_SAMPLES = 500
_WARMED: set[str] = set()  # engines run once in this process already (the warm-up is needed once)


@dataclass(frozen=True)
class EngineScore:
    engine: str  # its spec: the name, with the parameters that differ from the defaults
    offline: bool
    total_rmse_deg: float  # NaN without a reference attitude
    heading_rmse_deg: float
    inclination_rmse_deg: float
    position_rmse_m: float  # NaN without a reference position
    position_final_m: float
    trajectory: TrajectorySummary
    samples_per_cpu_s: float
    detector: str = (
        ""  # the stationary detector's spec when one was chosen for it (a sweep), else ""
    )
    alignment: dict | None = (
        None  # the reference's frames fitted to this engine's estimate (imuscope.core.analysis.alignment), if aligned
    )

    @property
    def label(self) -> str:
        """The row's name: the engine's spec, and the detector's when one was chosen."""
        return f"{self.engine} [{self.detector}]" if self.detector else self.engine

    def as_dict(self) -> dict:
        return {
            "engine": self.engine,
            "detector": self.detector,
            "offline": self.offline,
            "total_rmse_deg": self.total_rmse_deg,
            "heading_rmse_deg": self.heading_rmse_deg,
            "inclination_rmse_deg": self.inclination_rmse_deg,
            "position_rmse_m": self.position_rmse_m,
            "position_final_m": self.position_final_m,
            "trajectory": self.trajectory.as_dict(),
            "samples_per_cpu_s": self.samples_per_cpu_s,
            "alignment": self.alignment,
        }


@dataclass(frozen=True)
class ScoreColumn:
    """One figure of a score table, as ``imuscope score`` and the window's dialog show it."""

    title: str
    digits: int
    value: Callable[[EngineScore], float]
    description: str
    error: bool = (
        True  # an error against the reference: lower is better (the dialog marks the best)
    )


SCORE_COLUMNS = (
    ScoreColumn(
        "total°",
        2,
        lambda s: s.total_rmse_deg,
        "RMSE of the whole attitude error against the reference, °",
    ),
    ScoreColumn(
        "heading°",
        2,
        lambda s: s.heading_rmse_deg,
        "RMSE of the heading error (about the vertical), °",
    ),
    ScoreColumn(
        "inclin.°", 2, lambda s: s.inclination_rmse_deg, "RMSE of the inclination (tilt) error, °"
    ),
    ScoreColumn(
        "pos RMSE m",
        3,
        lambda s: s.position_rmse_m,
        "RMSE of the distance to the reference position, moved to start where the estimate starts, m",
    ),
    ScoreColumn(
        "pos end m",
        3,
        lambda s: s.position_final_m,
        "distance to the reference position at the end, m",
    ),
    ScoreColumn(
        "path m", 2, lambda s: s.trajectory.path_m, "length of the estimated path, m", error=False
    ),
    ScoreColumn(
        "end→start m",
        3,
        lambda s: s.trajectory.end_to_start_m,
        "how far from its start the estimate ended (a walk back to its start: the loop-closure error), m",
        error=False,
    ),
    ScoreColumn(
        "on ground m",
        3,
        lambda s: s.trajectory.end_to_start_horizontal_m,
        "the same on the ground plane (E, N only), m",
        error=False,
    ),
    ScoreColumn(
        "k samples/s",
        0,
        lambda s: s.samples_per_cpu_s / 1e3,
        "the whole pipeline's speed, thousands of samples per CPU second",
        error=False,
    ),
)
"""The attitude and position errors need the log's reference; the rest is there for every log.
Where a trajectory ends against its start is an error only when the motion returned to its start,
which the user knows and the log does not say, so it is never marked as the best."""


def best_rows(scores) -> dict[int, int]:
    """Column index (in SCORE_COLUMNS) → the row with the lowest error, for the error columns
    some score has a value in (what the dialog and the report mark as the best)."""
    best = {}
    for c, column in enumerate(SCORE_COLUMNS):
        known = [
            (column.value(s), r)
            for r, s in enumerate(scores)
            if column.error and math.isfinite(column.value(s))
        ]
        if known:
            best[c] = min(known)[1]
    return best


def figure_text(value: float, digits: int) -> str:
    """A figure with ``digits`` decimals; "–" when the log has nothing to give it."""
    return "–" if not math.isfinite(value) else f"{value:.{digits}f}"


def engine_specs(text: str | None, sweeps=(), offline: bool = False) -> list[str]:
    """``"tuned,vqf:tauMag=15,tauAcc=2"`` → the engines' canonical specs, checked (None or "all":
    every engine); each ``sweeps`` entry ("tauMag=5,10,20") multiplies them by its values
    (imuscope.core.fusion.registry.sweep_specs). ValueError names a wrong engine or parameter."""
    if text is None or text.strip() == "all":
        specs = list(ENGINES)
    else:
        specs = split_spec_list(text)
    if not specs:
        raise ValueError("no engine named: give NAME[,NAME…] or all")
    return sweep_specs(specs, list(sweeps), offline)


def score_engine(
    block: SampleBlock,
    engine_name: str,
    profile=None,
    offline: bool = False,
    zupt: bool = True,
    align: bool = False,
) -> EngineScore:
    """``engine_name`` (a name or a spec, "vqf:tauMag=15") through the whole pipeline on ``block``, scored.
    ``align``: the reference is in another frame (motion capture): its world and body rotations
    are fitted to the estimate first (``imuscope.core.analysis.alignment``) and reported in ``alignment``."""
    engine = get_engine(engine_name, profile=profile, offline=offline)
    offline = offline or not engine.causal
    if (
        engine.name not in _WARMED
    ):  # a first call pays for imports and caches: time the engine, not them
        process_block(
            block.take(slice(0, WARM_UP_SAMPLES)),
            engine=get_engine(engine_name, profile=profile, offline=offline),
            offline=offline,
            zupt=zupt,
            profile=profile,
        )
        _WARMED.add(engine.name)
    started = time.process_time()
    results = process_block(block, engine=engine, offline=offline, zupt=zupt, profile=profile)
    cpu_s = time.process_time() - started
    scores = {
        "total_rmse_deg": NAN,
        "heading_rmse_deg": NAN,
        "inclination_rmse_deg": NAN,
        "position_rmse_m": NAN,
        "position_final_m": NAN,
    }
    if has_reference_attitude(block) or has_reference_position(block):
        n = len(block)
        q_ref = block.true_quat if block.true_quat is not None else np.full((n, 4), np.nan)
        pos_ref = block.true_pos_m if has_reference_position(block) else np.full((n, 3), np.nan)
        alignment = None
        if align:
            from imuscope.core.analysis.alignment import align_attitude, align_position, fit_frames

            fitted = (
                fit_frames(results.quat, q_ref, block.moving)
                if has_reference_attitude(block)
                else None
            )
            if fitted is not None:
                q_ref = align_attitude(q_ref, fitted)
                alignment = fitted.as_dict()
            if has_reference_position(block):
                pos_ref, yaw_deg = align_position(pos_ref, results.pos_m, fitted)
                alignment = {**(alignment or {}), "position_yaw_deg": round(yaw_deg, 3)}
        found = truth_scores(results.quat, q_ref, results.pos_m, pos_ref, block.moving)
        scores.update(
            total_rmse_deg=found["total_rmse_deg"],
            heading_rmse_deg=found["heading_rmse_deg"],
            inclination_rmse_deg=found["inclination_rmse_deg"],
        )
        if has_reference_position(block):
            scores.update(
                position_rmse_m=found["position_rmse_m"], position_final_m=found["position_final_m"]
            )
    if has_reference_attitude(block) or has_reference_position(block):
        scores["alignment"] = alignment
    return EngineScore(
        engine=engine.spec,
        offline=offline,
        **scores,
        trajectory=summarise_trajectory(results.time_s, results.pos_m, results.vel_mps),
        samples_per_cpu_s=len(block) / cpu_s if cpu_s > 0 else NAN,
    )


def score_engines(
    block: SampleBlock,
    names,
    profile=None,
    offline: bool = False,
    zupt: bool = True,
    detectors=(None,),
    align: bool = False,
) -> list[EngineScore]:
    """:func:`score_engine` for each engine in ``names``, in that order; with ``detectors``
    (stationary-detector specs, imuscope.core.motion.zupt), each engine once per detector, the detector's
    thresholds in place of the profile's."""
    scores = []
    for detector in detectors:
        chosen = profile if detector is None else with_zupt_preset(profile, detector)
        for name in names:
            score = score_engine(block, name, chosen, offline=offline, zupt=zupt, align=align)
            scores.append(score if detector is None else replace(score, detector=detector))
    return scores


def mean_scores(per_log: list[list[EngineScore]]) -> dict[str, dict[str, float]]:
    """Row label (the engine, and the detector of a sweep) → the mean of each attitude and position figure over the logs that have it."""
    figures = (
        "total_rmse_deg",
        "heading_rmse_deg",
        "inclination_rmse_deg",
        "position_rmse_m",
        "position_final_m",
    )
    by_engine: dict[str, list[EngineScore]] = {}
    for scores in per_log:
        for score in scores:
            by_engine.setdefault(score.label, []).append(score)
    means = {}
    for engine, scores in by_engine.items():
        means[engine] = {"logs": len(scores)}
        for figure in figures:
            values = [getattr(s, figure) for s in scores]
            means[engine][figure] = _finite_mean(values)
            means[engine][f"{figure}_logs"] = int(np.isfinite(values).sum())
    return means


def mean_engine_scores(per_log: list[list[EngineScore]]) -> list[EngineScore]:
    """One row per engine (its label) over the logs of ``per_log``, in the order the rows first
    appear: each attitude and position error the mean over the logs that have it
    (:func:`mean_scores`), where each trajectory ended and the speed the mean over every log."""
    means = mean_scores(per_log)
    by_label: dict[str, list[EngineScore]] = {}
    for scores in per_log:
        for score in scores:
            by_label.setdefault(score.label, []).append(score)
    rows = []
    for label, scores in by_label.items():
        m = means[label]
        trajectory = TrajectorySummary(
            *(
                _finite_mean([getattr(s.trajectory, f.name) for s in scores])
                for f in fields(TrajectorySummary)
            )
        )
        rows.append(
            replace(
                scores[0],
                total_rmse_deg=m["total_rmse_deg"],
                heading_rmse_deg=m["heading_rmse_deg"],
                inclination_rmse_deg=m["inclination_rmse_deg"],
                position_rmse_m=m["position_rmse_m"],
                position_final_m=m["position_final_m"],
                trajectory=trajectory,
                samples_per_cpu_s=_finite_mean([s.samples_per_cpu_s for s in scores]),
            )
        )
    return rows


def _finite_mean(values) -> float:
    values = np.asarray(values, dtype=float)
    known = values[np.isfinite(values)]
    return float(known.mean()) if len(known) else NAN
