"""Do the tuned defaults of ``tuned`` and ``smooth`` hold on trials they were not chosen on?
Leave-one-out cross-validation on the BROAD trials in ../shared/data/broad, with the held-out
score as a ratio to the peer the engine must beat, in the same run.

    .venv/bin/python benchmarks/bench_tuning_cv.py [--values 5,9,14,20,28,40,56,80] [--json OUT]

The defaults chosen on these trials: ``tuned`` (online) changes VQF's ``tauMag``; ``smooth``
(offline) changes ``tauMag`` and takes the compass's delay out (``compass_lag_auto``, on or off).
Scoring a choice on the trials it was made on flatters it. Here, for each trial in turn, the
setting (every combination of the values) with the lowest mean total RMSE over the *other*
trials is chosen, and that trial is scored with it: the mean of those held-out scores is what
the choice can be expected to give on a new recording of this kind. Printed beside it, in the
same run: the peer (VQF online for ``tuned``, offline VQF for ``smooth``, default parameters),
VQF's default setting, the setting shipped, the held-out ratio to the peer, and the best setting
per trial (an oracle, a lower bound). Scoring is BROAD's (``bench_orientation_broad.score``):
total RMSE over movement == 1, degrees.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_orientation_broad import broad_dir, load_trial, score  # noqa: E402
from imuscope.core.fusion import engine_spec, get_engine  # noqa: E402

VQF_DEFAULT_TAU_MAG_S = 9.0

# engine: (peer engine, the parameters it tunes, each with the values to choose from besides
# tauMag's, VQF's own setting for them)
ENGINES = {
    "tuned": ("vqf", {}, {"tauMag": VQF_DEFAULT_TAU_MAG_S}),
    "smooth": (
        "vqf-offline",
        {"compass_lag_auto": [True, False]},
        {"tauMag": VQF_DEFAULT_TAU_MAG_S, "compass_lag_auto": False},
    ),
}


def settings_grid(engine: str, tau_values) -> list[dict]:
    """Every combination of the values the engine's tuned parameters are chosen from."""
    _, others, _ = ENGINES[engine]
    names = ["tauMag", *others]
    return [dict(zip(names, combo)) for combo in itertools.product(tau_values, *others.values())]


def errors_by_setting(trials, engine: str, settings) -> np.ndarray:
    """(trials, settings) total RMSE, degrees, of ``engine`` with each setting."""
    table = np.empty((len(trials), len(settings)))
    for i, trial in enumerate(trials):
        for j, setting in enumerate(settings):
            quat = get_engine(engine_spec(engine, setting)).process(trial["block"]).quat
            table[i, j] = score(quat, trial["opt_quat"], trial["movement"])["total"]
    return table


def peer_errors(trials, peer: str) -> np.ndarray:
    return np.array(
        [
            score(get_engine(peer).process(t["block"]).quat, t["opt_quat"], t["movement"])["total"]
            for t in trials
        ]
    )


def leave_one_out(table: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """Each trial's RMSE with the setting that did best on the others, and those settings' indices."""
    held_out, picks = np.empty(len(table)), []
    for i in range(len(table)):
        others = np.delete(table, i, axis=0).mean(axis=0)
        pick = int(np.argmin(others))
        held_out[i] = table[i, pick]
        picks.append(pick)
    return held_out, picks


def setting_text(setting: dict) -> str:
    return ",".join(
        f"{k}={'on' if v is True else 'off' if v is False else f'{v:g}'}"
        for k, v in setting.items()
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--values", default="5,9,14,20,28,40,56,80", help="tauMag values to choose from, s"
    )
    parser.add_argument("--json", default=None, help="also write the figures here")
    args = parser.parse_args()
    values = [float(v) for v in args.values.split(",")]
    paths = sorted(broad_dir().glob("*.mat"))
    if len(paths) < 3:
        print(f"bench_tuning_cv: fewer than 3 BROAD trials in {broad_dir()}", file=sys.stderr)
        return 2
    trials = [load_trial(path) for path in paths]
    report = {"trials": [t["name"] for t in trials], "tau_mag_values_s": values, "engines": {}}
    print(
        f"{len(trials)} BROAD trials, leave-one-out; tauMag chosen from {', '.join(f'{v:g}' for v in values)} s"
        f" (smooth: with compass_lag_auto on or off); mean total RMSE, degrees"
    )
    print(
        f"{'engine':<8}{'peer':<13}{'peer':>6}{'VQF setting':>13}{'shipped':>9}{'cross-validated':>17}"
        f"{'÷ peer':>8}{'oracle':>8}  picks"
    )
    for engine, (peer, _, vqf_setting) in ENGINES.items():
        shipped = {
            p.name: p.default for p in get_engine(engine).parameters if p.name in vqf_setting
        }
        settings = settings_grid(engine, values)
        extra = [s for s in (vqf_setting, shipped) if s not in settings]
        table = errors_by_setting(trials, engine, settings + extra)
        column = lambda s: (settings + extra).index(s)  # noqa: E731
        held_out, picks = leave_one_out(table[:, : len(settings)])
        peer_rmse = peer_errors(trials, peer)
        figures = {
            "peer": peer,
            "peer_mean": float(peer_rmse.mean()),
            "vqf_setting": float(table[:, column(vqf_setting)].mean()),
            "shipped": float(table[:, column(shipped)].mean()),
            "shipped_setting": shipped,
            "cross_validated": float(held_out.mean()),
            "cross_validated_over_peer": float(held_out.mean() / peer_rmse.mean()),
            "oracle": float(table.min(axis=1).mean()),
            "picks": [setting_text(settings[p]) for p in picks],
            "mean_by_setting": {
                setting_text(st): float(m)
                for st, m in zip(settings, table[:, : len(settings)].mean(axis=0))
            },
            "held_out_by_trial": {t["name"]: float(h) for t, h in zip(trials, held_out)},
            "peer_by_trial": {t["name"]: float(h) for t, h in zip(trials, peer_rmse)},
        }
        report["engines"][engine] = figures
        chosen = ", ".join(
            f"{s} ×{figures['picks'].count(s)}" for s in sorted(set(figures["picks"]))
        )
        print(
            f"{engine:<8}{peer:<13}{figures['peer_mean']:>6.2f}{figures['vqf_setting']:>13.2f}"
            f"{figures['shipped']:>9.2f}{figures['cross_validated']:>17.2f}{figures['cross_validated_over_peer']:>8.2f}"
            f"{figures['oracle']:>8.2f}  {chosen}"
        )
        print(f"{'':<8}shipped: {setting_text(shipped)}; mean over all trials by setting:")
        for text, mean in figures["mean_by_setting"].items():
            print(f"{'':<10}{text:<40}{mean:6.2f}")
    print("held out, per trial (engine / its peer):")
    for t in trials:
        print(
            f"  {t['name']:<44}"
            + "".join(
                f"{engine} {report['engines'][engine]['held_out_by_trial'][t['name']]:5.2f} / "
                f"{report['engines'][engine]['peer_by_trial'][t['name']]:5.2f}   "
                for engine in ENGINES
            )
        )
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
