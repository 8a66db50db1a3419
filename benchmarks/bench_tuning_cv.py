"""Does the tuning of ``tuned`` and ``smooth`` hold on trials it was not chosen on? Leave-one-out
cross-validation of ``tauMag`` on the BROAD trials in ../shared/data/broad.

    .venv/bin/python benchmarks/bench_tuning_cv.py [--values 5,9,14,20,28,40,56,80] [--json OUT]

Both imuscope engines differ from VQF's defaults in one value, ``tauMag``, picked on these same
trials (20 s online, 40 s offline). Scoring the pick on the trials it was picked on flatters it.
Here, for each trial in turn, the value with the lowest mean total RMSE over the *other* trials is
chosen, and that trial is scored with it: the mean of those held-out scores is what the tuning
can be expected to give on a new recording of this kind. Printed beside it, in the same run:
VQF's default (9 s), the value shipped, and the best value per trial (an oracle, a lower bound).
Scoring is BROAD's (``bench_orientation_broad.score``): total RMSE over movement == 1, degrees.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_orientation_broad import broad_dir, load_trial, score  # noqa: E402
from core.fusion import engine_spec, get_engine  # noqa: E402
from core.fusion.imuscope_engines import SMOOTH_TAU_MAG_S, TUNED_TAU_MAG_S  # noqa: E402

VQF_DEFAULT_TAU_MAG_S = 9.0
ENGINES = {"tuned": (VQF_DEFAULT_TAU_MAG_S, TUNED_TAU_MAG_S), "smooth": (VQF_DEFAULT_TAU_MAG_S, SMOOTH_TAU_MAG_S)}


def errors_by_value(trials, engine: str, values) -> np.ndarray:
    """(trials, values) total RMSE, degrees, of ``engine`` with each ``tauMag``."""
    table = np.empty((len(trials), len(values)))
    for i, trial in enumerate(trials):
        for j, value in enumerate(values):
            quat = get_engine(engine_spec(engine, {"tauMag": value})).process(trial["block"]).quat
            table[i, j] = score(quat, trial["opt_quat"], trial["movement"])["total"]
    return table


def leave_one_out(table: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """Each trial's RMSE with the value that did best on the others, and those values' indices."""
    held_out, picks = np.empty(len(table)), []
    for i in range(len(table)):
        others = np.delete(table, i, axis=0).mean(axis=0)
        pick = int(np.argmin(others))
        held_out[i] = table[i, pick]
        picks.append(pick)
    return held_out, picks


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--values", default="5,9,14,20,28,40,56,80", help="tauMag values to choose from, s")
    parser.add_argument("--json", default=None, help="also write the figures here")
    args = parser.parse_args()
    values = [float(v) for v in args.values.split(",")]
    paths = sorted(broad_dir().glob("*.mat"))
    if len(paths) < 3:
        print(f"bench_tuning_cv: fewer than 3 BROAD trials in {broad_dir()}", file=sys.stderr)
        return 2
    trials = [load_trial(path) for path in paths]
    report = {"trials": [t["name"] for t in trials], "values_s": values, "engines": {}}
    print(f"{len(trials)} BROAD trials; tauMag chosen from {', '.join(f'{v:g}' for v in values)} s; "
          "mean total RMSE, degrees")
    print(f"{'engine':<8}{'VQF default 9 s':>17}{'shipped':>15}{'cross-validated':>17}{'oracle':>9}  picks (s)")
    for engine, (vqf_default, shipped) in ENGINES.items():
        table = errors_by_value(trials, engine, sorted(set(values) | {vqf_default, shipped}))
        columns = sorted(set(values) | {vqf_default, shipped})
        held_out, picks = leave_one_out(table[:, [columns.index(v) for v in values]])
        figures = {"vqf_default": float(table[:, columns.index(vqf_default)].mean()),
                   "shipped": float(table[:, columns.index(shipped)].mean()), "shipped_tau_mag_s": shipped,
                   "cross_validated": float(held_out.mean()), "oracle": float(table.min(axis=1).mean()),
                   "picks_s": [values[p] for p in picks]}
        report["engines"][engine] = figures
        chosen = ", ".join(f"{v:g}×{figures['picks_s'].count(v)}" for v in sorted(set(figures["picks_s"])))
        print(f"{engine:<8}{figures['vqf_default']:>17.2f}{figures['shipped']:>10.2f} ({shipped:g} s)"
              f"{figures['cross_validated']:>17.2f}{figures['oracle']:>9.2f}  {chosen}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
