"""Leave-one-out cross-validation of the INS's foot-mounted choices on the twelve PyShoe trials.

    .venv/bin/python benchmarks/bench_ins_cv.py

1. **The SHOE threshold per log.** For every trial the INS (the engine's default noise, its stance
   height update, forward pass then the RTS smoother) runs at each threshold of
   ``imuscope.core.ins.stance_threshold.THRESHOLD_GRIDS["shoe"]``; each run gives the truth-free criterion
   (the mean squared velocity the filter predicts at the stance onsets) and, from the truth, the
   ARMSE-2D and the 2σ coverage. Rules scored on it:
   - *onset rule* (the ``auto`` preset's): the threshold of the smallest onset velocity, moved up
     while within ``tolerance`` × it; ``tolerance`` chosen by leave-one-out over a few values;
   - *impact rule* (the previous ``auto``): ``A × (p99 |f| / 3 g)^k``, (A, k) fitted on eleven
     trials, scored on the twelfth (interpolated in log-threshold on the grid);
   - the best single fixed threshold (in-sample) and the per-trial oracle (the truth picks: a
     bound, not a method); PyShoe's own per-trial figures (its SHOE, its best of five detectors).
2. **Dynamic process noise** (``acc_dynamic_noise_rts``, ``gyro_dynamic_noise_rts``) for the
   coverage: at each trial's onset-rule threshold, a grid of the two coefficients; leave-one-out
   picks the pair whose coverage on the other eleven is nearest 95 %, scored on the twelfth.

Every figure is printed in-sample and leave-one-out; the run's time is printed last.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from pyshoe_trials import armse_2d, pyshoe_trials

TOLERANCES = (1.0, 1.5, 2.0, 3.0)
AMPLITUDES = np.geomspace(1e4, 1e6, 21)
EXPONENTS = np.linspace(0.0, 6.0, 25)
DYNAMIC_GRID = [(a, g) for a in (0.0, 0.01, 0.02) for g in (0.0, 0.005, 0.01, 0.02)]
COVERAGE_AIM = 0.95


def coverage_2sigma(est_m, sd_m, truth_m) -> float:
    from bench_dead_reckoning import _coverage_2sigma

    return _coverage_2sigma(est_m, sd_m, truth_m)


class TrialRunner:
    """One trial's inputs prepared once; ``run(still, values)`` → (onset innovation, ARMSE, coverage)."""

    def __init__(self, trial):
        from imuscope.core.fusion.inputs import InputState

        self.trial = trial
        inputs = InputState(0.005).prepare(trial.block, need_mag=False)
        self.acc, self.gyro = inputs.acc_mps2, inputs.gyro_radps
        self.dt = np.asarray(inputs.dt_s, float).copy()
        self.dt[0] = 0.0
        self.interval = 0.005

    def run(self, still, values) -> tuple[float, float, float]:
        from imuscope.core.ins.engine import InsEngine
        from imuscope.core.ins.filter import forward, smooth
        from imuscope.core.ins.noise import filter_noise
        from imuscope.core.ins.stance_threshold import onset_innovation

        noise = filter_noise(values, stance_height=True)
        rot0 = InsEngine._start_attitude(self.acc, still, self.interval, None)
        run = forward(self.acc, self.gyro, self.dt, still, still, noise, rot0)
        if run.diverged_at is not None:
            return np.inf, np.inf, 0.0
        result = smooth(run, self.acc, self.gyro, self.dt, noise)
        truth = self.trial.truth_enu_m
        return (
            onset_innovation(run, self.acc, self.dt, still),
            armse_2d(result.pos, truth),
            coverage_2sigma(result.pos, np.sqrt(np.maximum(result.pos_var, 0.0)), truth),
        )


def threshold_tables(runners, values):
    from imuscope.core.ins.detectors import statistic
    from imuscope.core.ins.stance_threshold import THRESHOLD_GRIDS

    grid = THRESHOLD_GRIDS["shoe"]
    shape = (len(runners), len(grid))
    innovation, error, coverage = np.full(shape, np.inf), np.full(shape, np.inf), np.zeros(shape)
    for i, runner in enumerate(runners):
        value = statistic("shoe", runner.acc, runner.gyro, 5)
        for j, threshold in enumerate(grid):
            still = value < threshold
            if still.any() and not still.all():
                innovation[i, j], error[i, j], coverage[i, j] = runner.run(still, values)
        print(f"  {runner.trial.name}: ARMSE " + " ".join(f"{e:.3f}" for e in error[i]), flush=True)
    return grid, innovation, error, coverage


def leave_one_out(scores: np.ndarray, better=np.argmin) -> tuple[np.ndarray, list[int]]:
    """scores (options, trials): per held-out trial, the option best on the others; (the held-out
    trials' scores, the options chosen)."""
    held, chosen = [], []
    for i in range(scores.shape[1]):
        others = np.delete(scores, i, axis=1)
        pick = int(better(others))
        held.append(scores[pick, i])
        chosen.append(pick)
    return np.array(held), chosen


def main() -> int:
    import imuscope.core.fusion  # noqa: F401  (the registry first: it imports imuscope.core.ins.engine, which imports it)
    from imuscope.core.ins.parameters import INS_PARAMETERS
    from imuscope.core.ins.stance_threshold import _pick

    started = time.perf_counter()
    trials = pyshoe_trials()
    if not trials:
        print("(skipped: no PyShoe trials found)")
        return 0
    values = {p.name: p.default for p in INS_PARAMETERS}
    runners = [TrialRunner(t) for t in trials]
    names = [t.name for t in trials]
    pyshoe_best = np.array([t.pyshoe_error_m.min() for t in trials])
    pyshoe_shoe = np.array([t.pyshoe_error_m[0] for t in trials])

    from imuscope.core.ins.stance_threshold import THRESHOLD_GRIDS

    print(
        "1. SHOE threshold per trial; ARMSE-2D (m) on the grid",
        " ".join(f"{g:.2g}" for g in THRESHOLD_GRIDS["shoe"]),
    )
    from imuscope.core.ins.stance_threshold import search_values

    print(
        "   (the search's filter: the engine's defaults without the dynamic process noise, as the auto preset runs it)"
    )
    grid, innovation, error, coverage = threshold_tables(runners, search_values(values))
    picks = np.array(
        [[_pick(innovation[i], tol) for i in range(len(trials))] for tol in TOLERANCES]
    )
    onset_scores = np.take_along_axis(error, picks.T, axis=1).T  # (tolerances, trials)
    onset_loo, tol_chosen = leave_one_out(onset_scores, better=lambda s: np.argmin(s.mean(axis=1)))
    from imuscope.core.ins.stance_threshold import ONSET_TOLERANCE

    default_tol = TOLERANCES.index(ONSET_TOLERANCE)
    print(
        "onset rule, in-sample mean / worst per tolerance: "
        + ", ".join(
            f"{tol:g}: {s.mean():.3f} / {s.max():.3f}" for tol, s in zip(TOLERANCES, onset_scores)
        )
    )
    print(
        f"onset rule, leave-one-out (tolerance chosen on the other eleven): mean {onset_loo.mean():.3f} m, "
        f"worst {onset_loo.max():.3f} m; tolerances chosen {sorted(set(TOLERANCES[c] for c in tol_chosen))}"
    )

    impacts = np.array([np.percentile(np.linalg.norm(t.block.acc_g, axis=1), 99) for t in trials])
    log_grid = np.log(grid)
    finite_error = np.where(np.isfinite(error), error, 20.0)
    at = lambda i, threshold: np.interp(np.log(threshold), log_grid, finite_error[i])
    impact_table = np.array(
        [
            [at(i, a * (impacts[i] / 3.0) ** k) for i in range(len(trials))]
            for a in AMPLITUDES
            for k in EXPONENTS
        ]
    )
    impact_loo, _ = leave_one_out(impact_table, better=lambda s: np.argmin(s.mean(axis=1)))
    best_impact = int(np.argmin(impact_table.mean(axis=1)))
    print(
        f"impact rule: in-sample mean {impact_table[best_impact].mean():.3f} m; leave-one-out mean "
        f"{impact_loo.mean():.3f} m, worst {impact_loo.max():.3f} m"
    )
    fixed = finite_error.mean(axis=0)
    fixed_loo, _ = leave_one_out(finite_error.T, better=lambda s: np.argmin(s.mean(axis=1)))
    print(
        f"best fixed threshold {grid[np.argmin(fixed)]:.3g}: in-sample mean {fixed.min():.3f} m; leave-one-out "
        f"mean {fixed_loo.mean():.3f} m"
    )
    oracle = finite_error.min(axis=1)
    print(f"per-trial oracle (the truth picks the threshold): mean {oracle.mean():.3f} m")
    print(
        f"PyShoe per trial: its SHOE mean {pyshoe_shoe.mean():.3f} m, its best of five {pyshoe_best.mean():.3f} m"
    )
    print()
    print(
        f"{'trial':<21}{'threshold':>10}{'onset m/s':>10}{'ARMSE':>8}{'LOO':>8}{'2σ cov':>8}{'oracle':>8}"
        f"{'PyShoe SHOE':>12}{'PyShoe best':>12}{'ratio':>7}"
    )
    for i, name in enumerate(names):
        j = picks[default_tol, i]
        print(
            f"{name:<21}{grid[j]:>10.3g}{np.sqrt(innovation[i, j]):>10.3f}{error[i, j]:>8.3f}{onset_loo[i]:>8.3f}"
            f"{100 * coverage[i, j]:>7.0f}%{oracle[i]:>8.3f}{pyshoe_shoe[i]:>12.3f}{pyshoe_best[i]:>12.3f}"
            f"{error[i, j] / pyshoe_best[i]:>6.2f}×"
        )
    chosen_error = onset_scores[default_tol]
    print(
        f"{'mean':<21}{'':>10}{'':>10}{chosen_error.mean():>8.3f}{onset_loo.mean():>8.3f}"
        f"{100 * np.mean(coverage[np.arange(len(trials)), picks[default_tol]]):>7.0f}%{oracle.mean():>8.3f}"
        f"{pyshoe_shoe.mean():>12.3f}{pyshoe_best.mean():>12.3f}{chosen_error.mean() / pyshoe_best.mean():>6.2f}×"
    )
    print(
        f"trials worse than 0.2 m: {int(np.sum(chosen_error > 0.2))} in-sample, {int(np.sum(onset_loo > 0.2))} LOO"
    )
    print()

    print(
        "2. Dynamic process noise (acc_dynamic_noise_rts, gyro_dynamic_noise_rts) at each trial's onset-rule threshold"
    )
    from imuscope.core.ins.detectors import statistic

    dyn_error = np.zeros((len(DYNAMIC_GRID), len(trials)))
    dyn_coverage = np.zeros_like(dyn_error)
    for i, runner in enumerate(runners):
        still = statistic("shoe", runner.acc, runner.gyro, 5) < grid[picks[default_tol, i]]
        for k, (acc_k, gyro_k) in enumerate(DYNAMIC_GRID):
            changed = {**values, "acc_dynamic_noise_rts": acc_k, "gyro_dynamic_noise_rts": gyro_k}
            _, dyn_error[k, i], dyn_coverage[k, i] = runner.run(still, changed)
    print(
        f"{'acc, gyro (√s)':<16}{'ARMSE mean':>11}{'worst':>8}{'2σ coverage mean':>18}{'min':>6}  per trial"
    )
    for k, pair in enumerate(DYNAMIC_GRID):
        print(
            f"{str(pair):<16}{dyn_error[k].mean():>11.3f}{dyn_error[k].max():>8.3f}{100 * dyn_coverage[k].mean():>17.0f}%"
            f"{100 * dyn_coverage[k].min():>5.0f}%  "
            + " ".join(f"{100 * c:.0f}" for c in dyn_coverage[k])
        )
    miss = np.abs(dyn_coverage - COVERAGE_AIM)
    held_miss, dyn_chosen = leave_one_out(miss, better=lambda s: np.argmin(s.mean(axis=1)))
    cov_loo = dyn_coverage[dyn_chosen, np.arange(len(trials))]
    err_loo = dyn_error[dyn_chosen, np.arange(len(trials))]
    default_pair = (values["acc_dynamic_noise_rts"], values["gyro_dynamic_noise_rts"])
    k = (
        DYNAMIC_GRID.index(default_pair)
        if default_pair in DYNAMIC_GRID
        else int(np.argmin(np.abs(miss.mean(axis=1))))
    )
    print(
        f"default {default_pair}: in-sample coverage {100 * dyn_coverage[k].mean():.0f}% (trials "
        f"{100 * dyn_coverage[k].min():.0f}–{100 * dyn_coverage[k].max():.0f}%), ARMSE {dyn_error[k].mean():.3f} m"
    )
    print(
        f"leave-one-out (the pair whose coverage per trial on the other eleven is nearest {100 * COVERAGE_AIM:.0f}%): coverage "
        f"{100 * cov_loo.mean():.0f}% (trials {100 * cov_loo.min():.0f}–{100 * cov_loo.max():.0f}%), ARMSE "
        f"{err_loo.mean():.3f} m; pairs chosen {sorted(set(DYNAMIC_GRID[c] for c in dyn_chosen))}"
    )
    print()
    print("3. The auto preset as it runs (onset-rule threshold, default dynamic noise), per trial")
    print(
        f"{'trial':<21}{'threshold':>10}{'ARMSE':>8}{'2σ cov':>8}{'LOO ARMSE':>10}{'LOO cov':>8}{'PyShoe SHOE':>12}"
        f"{'PyShoe best':>12}{'ratio':>7}"
    )
    final_error, final_coverage = dyn_error[k], dyn_coverage[k]
    loo_final, loo_final_coverage = np.zeros(len(trials)), np.zeros(len(trials))
    for i, runner in enumerate(
        runners
    ):  # the held-out trial at its fold's tolerance, with the default noise
        still = statistic("shoe", runner.acc, runner.gyro, 5) < grid[picks[tol_chosen[i], i]]
        _, loo_final[i], loo_final_coverage[i] = runner.run(still, values)
    for i, name in enumerate(names):
        print(
            f"{name:<21}{grid[picks[default_tol, i]]:>10.3g}{final_error[i]:>8.3f}{100 * final_coverage[i]:>7.0f}%"
            f"{loo_final[i]:>10.3f}{100 * loo_final_coverage[i]:>7.0f}%{pyshoe_shoe[i]:>12.3f}{pyshoe_best[i]:>12.3f}"
            f"{final_error[i] / pyshoe_best[i]:>6.2f}×"
        )
    print(
        f"{'mean':<21}{'':>10}{final_error.mean():>8.3f}{100 * final_coverage.mean():>7.0f}%{loo_final.mean():>10.3f}"
        f"{100 * loo_final_coverage.mean():>7.0f}%{pyshoe_shoe.mean():>12.3f}{pyshoe_best.mean():>12.3f}"
        f"{final_error.mean() / pyshoe_best.mean():>6.2f}×"
    )
    print(
        f"{'worst':<21}{'':>10}{final_error.max():>8.3f}{100 * final_coverage.min():>7.0f}%{loo_final.max():>10.3f}"
        f"{100 * loo_final_coverage.min():>7.0f}%{pyshoe_shoe.max():>12.3f}{pyshoe_best.max():>12.3f}"
    )
    print(
        "   (LOO: each trial at the tolerance chosen on the other eleven, with the default dynamic noise; "
        f"trials worse than 0.2 m: {int(np.sum(final_error > 0.2))} in-sample, {int(np.sum(loo_final > 0.2))} LOO)"
    )
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
