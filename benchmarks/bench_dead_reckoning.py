"""Dead reckoning: the INS against its peers on PyShoe's trials, x-io's walk, BROAD 14, drift at rest.

    .venv/bin/python benchmarks/bench_dead_reckoning.py

0. The INS engine (``ins``, its ``auto`` detector, default settings: what ``imuscope process LOG``
   runs offline with no flags, imuscope.core.fusion.registry.DEFAULT_DEAD_RECKONING) against, in the same
   run: today's ``smooth`` offline pipeline (default and foot thresholds), a plain threshold-ZUPT
   integrator (``tuned``, causal, foot thresholds) and PyShoe's own figures read from each
   trial's ``trial_error`` (SHOE, and the best of its five detectors per trial). PyShoe's
   ARMSE-2D (``pyshoe_trials.armse_2d``); the 2σ coverage: the share of samples whose true
   horizontal position lies inside the INS's 2σ ellipse (Mahalanobis distance ≤ 2, the
   position's E/N standard deviations turned with the ARMSE alignment); speed in samples/s.
   Then x-io's loop closure and BROAD 14's position RMSE after a fitted yaw, INS against smooth
   and against "the board never moved", with the INS's uncertainty at the end of each motion
   phase and at the rest after it.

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

from bench_orientation_broad import (
    broad_dir,
    load_trial,
    rest_gyro_calibration,
    shared_data,
)

from imuscope.core.fusion import get_engine
from imuscope.core.motion.pipeline import process_block
from imuscope.core.motion.distance import summarise_trajectory

FOOT_ZUPT = {"zupt": {"preset": "foot"}}
XIO_LOOP_CLOSURE_M = 0.082


def loop_closure() -> list[str]:
    from imuscope.core.logs import read_log

    path = shared_data() / "xio-gait" / "short_walk.csv"
    if not path.exists():
        return [f"(skipped: {path} not found)"]
    block = read_log(path)
    lines = [
        "1. x-io walk loop closure (end − start position, m; 'ground': E and N only); x-io's tracker: 0.082 m",
        f"{'engine':<14}{'live ZUPT':>11}{'offline ZUPT':>14}{'ground':>9}{'no ZUPT':>10}{'path m':>9}",
    ]
    for engine in ("tuned", "fusion", "vqf", "smooth", "seed"):
        live, offline, plain = (
            summarise_trajectory(r.time_s, r.pos_m, r.vel_mps)
            for r in (
                process_block(block, engine=engine, profile=FOOT_ZUPT),
                process_block(block, engine=engine, profile=FOOT_ZUPT, offline=True),
                process_block(block, engine=engine, zupt=False),
            )
        )
        lines.append(
            f"{engine:<14}{live.end_to_start_m:>11.3f}{offline.end_to_start_m:>14.3f}"
            f"{offline.end_to_start_horizontal_m:>9.3f}{plain.end_to_start_m:>10.1f}"
            f"{offline.path_horizontal_m:>9.1f}"
        )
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
    lines = [
        "2. BROAD trial 14: position error per motion segment vs opt_pos (m): end error / RMSE",
        f"{'engine':<22}"
        + "".join(
            f"{f'seg {i + 1} ({t[b - 1] - t[a]:.0f} s)':>18}" for i, (a, b) in enumerate(segments)
        )
        + f"{'ZUPT rest found':>17}",
    ]
    for engine, offline in (
        ("tuned", False),
        ("smooth", True),
        ("vqf-offline", True),
        ("seed", False),
        ("seed+cal", False),
    ):
        for zupt in (True, False):
            profile = rest_gyro_calibration(trial) if engine == "seed+cal" else None
            r = process_block(
                trial["block"],
                engine=engine.replace("+cal", ""),
                offline=offline,
                zupt=zupt,
                profile=profile,
            )
            cells = []
            for a, b in segments:
                est = r.pos_m[a:b] - r.pos_m[a]
                truth = ref[a:b] - ref[a]
                ok = np.all(np.isfinite(truth), axis=1)
                err = np.linalg.norm(est[ok] - truth[ok], axis=1)
                cells.append(f"{err[-1]:>8.2f} /{np.sqrt(np.mean(err**2)):>7.2f} ")
            found = (r.stationary & ~moving).sum() / max((~moving).sum(), 1)
            label = f"{engine}{' offl' if offline else ''}{'' if zupt else ' noZUPT'}"
            lines.append(
                f"{label:<22}" + "".join(f"{c:>18}" for c in cells) + f"{100 * found:>16.0f}%"
            )
    return lines


def rest_drift() -> list[str]:
    from imuscope.core.simulator import Simulator

    lines = [
        "3. Indicated position drift at rest (simulated 1056, 30 s, gyro calibrated), cm/s mean / peak",
        f"{'interval':<10}"
        + "".join(
            f"{h:>22}"
            for h in ("seed, no ZUPT", "seed, ZUPT", "tuned, no ZUPT", "tuned, ZUPT", "INS")
        ),
    ]
    for interval_ms in (2, 4, 10, 20):
        sim = Simulator("rest", seed=0, sample_interval_ms=interval_ms)
        block = sim.generate(0, 30)
        profile = {"gyro_offsets_dps": sim.errors.gyro_bias_dps.tolist()}
        cells = []
        for engine, zupt, offline in (
            ("seed", False, False),
            ("seed", True, False),
            ("tuned", False, False),
            ("tuned", True, False),
            ("ins", True, True),
        ):
            r = process_block(block, engine=engine, zupt=zupt, profile=profile, offline=offline)
            per_s = int(round(1000 / interval_ms))
            p = r.pos_m[::per_s]
            rate = np.linalg.norm(np.diff(p, axis=0), axis=1) * 100.0  # cm per 1 s
            cells.append(f"{rate.mean():>10.2f} /{rate.max():>8.2f}  ")
        lines.append(f"{f'{interval_ms} ms':<10}" + "".join(f"{c:>22}" for c in cells))
    lines.append(
        "   (the report: ≈ 8 cm/s mean, peaks 18–23 at 2 ms; ≈ 4 cm/s, peaks 15–18 at 10 ms)"
    )
    return lines


def _coverage_2sigma(est_m, sd_m, truth_m) -> float:
    from pyshoe_trials import aligned_2d

    est, truth = aligned_2d(est_m, truth_m)
    e0, t0 = np.asarray(est_m)[0, :2], np.asarray(truth_m)[0, :2]
    raw = np.asarray(est_m)[:, :2] - e0
    far = np.flatnonzero(np.linalg.norm(np.asarray(truth_m)[:, :2] - t0, axis=1) >= 0.8)
    at = int(far[0]) if len(far) else len(est) - 1
    turn = np.arctan2(est[at, 1], est[at, 0]) - np.arctan2(raw[at, 1], raw[at, 0])
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    var = np.asarray(sd_m)[:, :2] ** 2 + 1e-12
    diff = truth - est
    cov = np.einsum("ij,nj,kj->nik", rot, var, rot)
    m2 = np.einsum("ni,nij,nj->n", diff, np.linalg.inv(cov), diff)
    return float(np.mean(m2 <= 4.0))


def ins_against_peers() -> list[str]:
    from pyshoe_trials import armse_2d, pyshoe_trials

    from imuscope.core.fusion.registry import DEFAULT_DEAD_RECKONING

    trials = pyshoe_trials()
    if not trials:
        return ["(skipped: no PyShoe trials found)"]
    peers = [
        ("INS default", dict(engine=DEFAULT_DEAD_RECKONING, offline=True, profile=None)),
        ("smooth offl", dict(engine="smooth", offline=True, profile=None)),
        ("smooth foot", dict(engine="smooth", offline=True, profile=FOOT_ZUPT)),
        ("ZUPT integ.", dict(engine="tuned", offline=False, profile=FOOT_ZUPT)),
    ]
    lines = [
        "0. PyShoe Vicon trials, ARMSE-2D (m); PyShoe's own from trial_error; INS 2σ coverage and detector",
        f"{'trial':<21}"
        + "".join(f"{name:>13}" for name, _ in peers)
        + f"{'PyShoe SHOE':>13}{'PyShoe best':>13}"
        + f"{'INS 2σ':>8}  detector",
    ]
    table, coverage, samples = [], [], 0
    seconds = {name: 0.0 for name, _ in peers}
    for trial in trials:
        row = []
        samples += len(trial.block)
        for name, kw in peers:
            t0 = time.perf_counter()
            engine = get_engine(kw["engine"], profile=kw["profile"], offline=kw["offline"])
            r = process_block(
                trial.block, engine=engine, offline=kw["offline"], profile=kw["profile"]
            )
            seconds[name] += time.perf_counter() - t0
            if name == "INS default":
                coverage.append(
                    _coverage_2sigma(r.pos_m, r.diagnostics["pos_sd_m"], trial.truth_enu_m)
                )
                detector = engine.choice.get("detector")
            row.append(armse_2d(r.pos_m, trial.truth_enu_m))
        row += [trial.pyshoe_error_m[0], trial.pyshoe_error_m.min()]
        table.append(row)
        lines.append(
            f"{trial.name:<21}"
            + "".join(f"{v:>13.3f}" for v in row)
            + f"{100 * coverage[-1]:>7.0f}%  {detector}"
        )
    table = np.array(table)
    lines.append(
        f"{'mean':<21}"
        + "".join(f"{v:>13.3f}" for v in table.mean(axis=0))
        + f"{100 * np.mean(coverage):>7.0f}%"
    )
    lines.append(
        f"{'worst':<21}"
        + "".join(f"{v:>13.3f}" for v in table.max(axis=0))
        + f"{100 * np.min(coverage):>7.0f}%"
    )
    ratio = table.mean(axis=0) / table[:, 0].mean()
    lines.append(f"{'mean / INS':<21}" + "".join(f"{v:>12.2f}×" for v in ratio))
    from imuscope.core.ins.kernel import compiled

    lines.append(
        "samples/s, whole pipeline: "
        + ", ".join(f"{name} {samples / sec:,.0f}" for name, sec in seconds.items())
        + f" (INS loops {'compiled by numba' if compiled() else 'in Python'}; first-call compile not counted"
        " only if cached)"
    )
    return lines


def ins_xio_and_broad() -> list[str]:
    from imuscope.core.fusion.registry import DEFAULT_DEAD_RECKONING
    from imuscope.core.logs import read_log

    lines = []
    path = shared_data() / "xio-gait" / "short_walk.csv"
    if path.exists():
        block = read_log(path)
        for label, engine, offline, profile in (
            ("INS default", DEFAULT_DEAD_RECKONING, True, None),
            ("smooth offline, foot", "smooth", True, FOOT_ZUPT),
            ("smooth offline, default", "smooth", True, None),
        ):
            r = process_block(block, engine=engine, offline=offline, profile=profile)
            s = summarise_trajectory(r.time_s, r.pos_m, r.vel_mps)
            extra = ""
            if "pos_sd_m" in r.diagnostics:
                extra = f", end 1σ E/N/U {np.array2string(r.diagnostics['pos_sd_m'][-1], precision=3)} m"
            lines.append(
                f"x-io walk loop closure, {label}: {1000 * s.end_to_start_m:.0f} mm "
                f"(ground {1000 * s.end_to_start_horizontal_m:.0f} mm, path {s.path_horizontal_m:.1f} m){extra}"
            )
        lines.append("  (x-io's own tracker: 82 mm)")
    path = broad_dir() / "14_undisturbed_slow_translation_with_breaks_B.mat"
    if path.exists():
        trial = load_trial(path)
        ref = trial["opt_pos"]
        ok = np.all(np.isfinite(ref), axis=1)
        truth = ref - ref[ok][0]
        never = float(np.sqrt(np.mean(np.sum(truth[ok] ** 2, axis=1))))
        from imuscope.core.motion.zupt import with_zupt_preset

        hand = with_zupt_preset(None, "hand")
        for label, engine, offline, profile in (
            ("INS default (auto)", DEFAULT_DEAD_RECKONING, True, None),
            ("INS forced, hand detector", "ins", True, hand),
            ("smooth offline", "smooth", True, None),
        ):
            r = process_block(
                trial["block"],
                engine=get_engine(engine, profile=profile, offline=offline),
                offline=offline,
                profile=profile,
            )
            est = r.pos_m - r.pos_m[0]
            lines.append(
                f"BROAD 14, {label}: position RMSE after a fitted yaw {_rmse_fitted_yaw(est[ok], truth[ok]):.3f} m "
                f"(never moved: {never:.3f} m)"
            )
            if "pos_sd_m" in r.diagnostics:
                moving = trial["movement"]
                edges = np.flatnonzero(np.diff(np.concatenate([[0], moving.astype(int), [0]])))
                sd = np.linalg.norm(r.diagnostics["pos_sd_m"], axis=1)
                cells = [f"{sd[a]:.3f}→{sd[b - 1]:.3f}" for a, b in zip(edges[0::2], edges[1::2])]
                lines.append(
                    f"  INS 1σ (m, 3D) at start→end of each motion phase: {', '.join(cells)}"
                )
    return lines


def _rmse_fitted_yaw(est, truth) -> float:
    """RMSE (m, 3D) after the yaw (rotation about up) that best fits est to truth (least squares)."""
    h = est[:, :2].T @ truth[:, :2]
    turn = np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    c, s = np.cos(turn), np.sin(turn)
    turned = est.copy()
    turned[:, :2] = est[:, :2] @ np.array([[c, s], [-s, c]])
    return float(np.sqrt(np.mean(np.sum((turned - truth) ** 2, axis=1))))


def main() -> int:
    started = time.perf_counter()
    for part in (ins_against_peers, ins_xio_and_broad, loop_closure, broad_segments, rest_drift):
        print("\n".join(part()))
        print()
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
