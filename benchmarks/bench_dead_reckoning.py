"""Dead reckoning: loop closure on x-io's walk, BROAD trial 14 per motion segment, drift at rest.

    .venv/bin/python benchmarks/bench_dead_reckoning.py

1. ``xio-gait/short_walk.csv`` (foot-mounted, ~25 m, ends where it starts): distance between the
   final and the initial indicated position; x-io's own zero-velocity tracker closes it to 82 mm.
   Zero-velocity thresholds for a foot-mounted unit (the walk's stance phases still show up to
   ~60 °/s and ±0.1 g): the ``foot`` preset, passed as a profile like any other device profile.
2. BROAD trial 14 (slow translation with rest breaks): per motion segment (movement == 1), the
   indicated displacement against ``opt_pos`` (both taken from the segment's start): error at the
   segment's end and RMSE over it, with the default (hand-held) thresholds. ``seed+cal``: the
   report's method with gyro offsets from the trial's first 2 s of rest (its calibration step).
3. The report's figure: indicated position drift while the device rests, cm/s (mean and peak of
   the 1-s displacement rate), on the simulator's ``rest`` scenario (1056 error model, gyro offsets
   calibrated, 30 s) at 2, 4, 10 and 20 ms, with and without zero-velocity updates. The report
   measured ≈ 8 cm/s mean (peaks 18–23) at 2 ms and ≈ 4 cm/s (peaks 15–18) at 10 ms.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_orientation_broad import broad_dir, load_trial, rest_gyro_calibration, shared_data  # noqa: E402
from core.pipeline import process_block  # noqa: E402
from core.trajectory import summarise_trajectory  # noqa: E402

FOOT_ZUPT = {"zupt": {"preset": "foot"}}
XIO_LOOP_CLOSURE_M = 0.082


def loop_closure() -> list[str]:
    from core.logs import read_log

    path = shared_data() / "xio-gait" / "short_walk.csv"
    if not path.exists():
        return [f"(skipped: {path} not found)"]
    block = read_log(path)
    lines = ["1. x-io walk loop closure (end − start position, m; 'ground': E and N only); x-io's tracker: 0.082 m",
             f"{'engine':<14}{'live ZUPT':>11}{'offline ZUPT':>14}{'ground':>9}{'no ZUPT':>10}{'path m':>9}"]
    for engine in ("tuned", "fusion", "vqf", "smooth", "seed"):
        live, offline, plain = (summarise_trajectory(r.time_s, r.pos_m, r.vel_mps) for r in (
            process_block(block, engine=engine, profile=FOOT_ZUPT),
            process_block(block, engine=engine, profile=FOOT_ZUPT, offline=True),
            process_block(block, engine=engine, zupt=False)))
        lines.append(f"{engine:<14}{live.end_to_start_m:>11.3f}{offline.end_to_start_m:>14.3f}"
                     f"{offline.end_to_start_horizontal_m:>9.3f}{plain.end_to_start_m:>10.1f}"
                     f"{offline.path_horizontal_m:>9.1f}")
    return lines


def broad_segments() -> list[str]:
    path = broad_dir() / "14_undisturbed_slow_translation_with_breaks_B.mat"
    if not path.exists():
        return [f"(skipped: {path} not found)"]
    trial = load_trial(path)
    moving = trial["movement"]
    t = trial["block"].time_s
    edges = np.flatnonzero(np.diff(np.concatenate([[0], moving.astype(int), [0]])))
    segments = list(zip(edges[0::2], edges[1::2]))
    ref = trial["opt_pos"]
    lines = ["2. BROAD trial 14: position error per motion segment vs opt_pos (m): end error / RMSE",
             f"{'engine':<22}" + "".join(f"{f'seg {i + 1} ({t[b - 1] - t[a]:.0f} s)':>18}" for i, (a, b) in enumerate(segments))
             + f"{'ZUPT rest found':>17}"]
    for engine, offline in (("tuned", False), ("smooth", True), ("vqf-offline", True), ("seed", False), ("seed+cal", False)):
        for zupt in (True, False):
            profile = rest_gyro_calibration(trial) if engine == "seed+cal" else None
            r = process_block(trial["block"], engine=engine.replace("+cal", ""), offline=offline, zupt=zupt, profile=profile)
            cells = []
            for a, b in segments:
                est = r.pos_m[a:b] - r.pos_m[a]
                truth = ref[a:b] - ref[a]
                ok = np.all(np.isfinite(truth), axis=1)
                err = np.linalg.norm(est[ok] - truth[ok], axis=1)
                cells.append(f"{err[-1]:>8.2f} /{np.sqrt(np.mean(err ** 2)):>7.2f} ")
            found = (r.stationary & ~moving).sum() / max((~moving).sum(), 1)
            label = f"{engine}{' offl' if offline else ''}{'' if zupt else ' noZUPT'}"
            lines.append(f"{label:<22}" + "".join(f"{c:>18}" for c in cells) + f"{100 * found:>16.0f}%")
    return lines


def rest_drift() -> list[str]:
    from core.simulator import Simulator

    lines = ["3. Indicated position drift at rest (simulated 1056, 30 s, gyro calibrated), cm/s mean / peak",
             f"{'interval':<10}" + "".join(f"{h:>22}" for h in ("seed, no ZUPT", "seed, ZUPT", "tuned, no ZUPT", "tuned, ZUPT"))]
    for interval_ms in (2, 4, 10, 20):
        sim = Simulator("rest", seed=0, sample_interval_ms=interval_ms)
        block = sim.generate(0, 30)
        profile = {"gyro_offsets_dps": sim.errors.gyro_bias_dps.tolist()}
        cells = []
        for engine in ("seed", "tuned"):
            for zupt in (False, True):
                r = process_block(block, engine=engine, zupt=zupt, profile=profile)
                per_s = int(round(1000 / interval_ms))
                p = r.pos_m[::per_s]
                rate = np.linalg.norm(np.diff(p, axis=0), axis=1) * 100.0  # cm per 1 s
                cells.append(f"{rate.mean():>10.2f} /{rate.max():>8.2f}  ")
        lines.append(f"{f'{interval_ms} ms':<10}" + "".join(f"{c:>22}" for c in cells))
    lines.append("   (the report: ≈ 8 cm/s mean, peaks 18–23 at 2 ms; ≈ 4 cm/s, peaks 15–18 at 10 ms)")
    return lines


def main() -> int:
    started = time.perf_counter()
    for part in (loop_closure, broad_segments, rest_drift):
        print("\n".join(part()))
        print()
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
