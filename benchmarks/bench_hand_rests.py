"""Hand-held logs with rests: the ``auto`` INS path (imuscope.core.ins.rest_bounded) on BROAD's trials with
breaks, its settings by leave-one-out, its uncertainty phase by phase, and the peers.

    .venv/bin/python benchmarks/bench_hand_rests.py

Trials: the shared BROAD trials of the group ``with_breaks`` (trials.json), each with four motion
phases of 20–33 s between rests. Score: position RMSE (m, 3D) over the samples with an optical
reference, after the yaw that best fits the estimate to the truth (the log has no north), both
from their first sample. Peers in the same run: "the board never moved" (the estimate stays at
the start), today's ``smooth`` offline pipeline (the attitude engine, each motion segment's
velocity de-drifted), a plain threshold-ZUPT integrator (``tuned``, causal, hand thresholds) and
the 15-state INS forced onto the hand detector (``--engine ins --zupt-preset hand``).

1. The grid: the smooth engine's ``tauAcc`` for the tilt (``hand_tau_acc_s``) × the acceleration
   error's random walk (``hand_acc_error_walk_mps2_rts``) × the white acceleration error
   (``hand_acc_noise_mps2_rthz``), every trial.
2. Leave-one-out: tauAcc and the walk chosen by the mean RMSE on the other trials; the white
   noise, which sets the uncertainty, chosen so that the horizontal error lies inside the 2σ
   circle as often as a calibrated σ would have it (86 %) on the other trials. Then the same with
   tauAcc left at the smooth engine's own default (its attitude setting, not chosen on position):
   two settings chosen instead of three.
3. The defaults (imuscope.core.ins.engine): RMSE, the peers as ratios, the 2σ share, and per motion phase
   the position's sd at its start, its end, the velocity's sd at its peak and at the rest after.
   The charts of trial 14 go to docs/benchmarks/hand_rests_position_sd.svg and hand_rests_velocity_sd.svg.
4. The physics bound (docs/dead-reckoning.md): the 1σ error of one motion phase's displacement
   from the 1056's noise figures (imuscope.core.ins.noise), by Monte Carlo of the error model (tilt random
   walk from the gyro's white noise and bias walk, the accelerometer's white noise, the velocity
   integrating g × tilt), free (one end) and bounded at both ends (tilt, velocity and bias known
   at the rests: the regression residual of the displacement on them), for 20, 25, 30 s; and what
   the trials' own gyro does: the tilt of the bias-corrected gyro (the mean of the rest before)
   integrated through each phase, against the accelerometer's at the rest after, beside what the
   1056's white noise alone would give (N·√T).
5. The hand-held workspace prior (``hand_reach_m``) and the tilt re-levelled at each rest
   (rest_levelled_lin_acc, below: measured, not kept), beside the old variant (no prior, the smooth engine's tilt) in the same
   run: RMSE per trial for each reach, the reach chosen in-sample and leave-one-out (by the mean
   RMSE on the other trials), the 2σ share, the position sd at the end against the displacement
   estimated there.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_dead_reckoning import _rmse_fitted_yaw
from bench_orientation_broad import broad_dir, load_trial

TAUS_S = (0.5, 1.0, 2.0, 3.0)
WALKS = (1e-5, 1e-4, 1e-3)
NOISES = (0.003, 0.01, 0.03)
REACHES_M = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5)
SMALLEST_REACH_M = 0.3
"""The reach is chosen among REACHES_M ≥ this only: on BROAD the board rests on the same spot
(within 1 mm of the start) every time, so the smaller the reach the better it scores there; a
workspace sd below a third of an arm's reach would be the claim that the board comes back, which
the prior is not. 0.1 and 0.2 m are printed to show that."""
COVERAGE_2SIGMA_2D = 1.0 - np.exp(
    -2.0
)  # share inside the 2σ circle of a calibrated 2-D Gaussian: 86 %
CHARTS = (
    ROOT / "docs" / "benchmarks" / "hand_rests_position_sd.svg",
    ROOT / "docs" / "benchmarks" / "hand_rests_velocity_sd.svg",
)


def trials_with_breaks() -> list[dict]:
    listing = broad_dir() / "trials.json"
    if not listing.exists():
        return []
    groups = json.loads(listing.read_text())["trials"]
    names = [name for name, t in groups.items() if "with_breaks" in t["groups"]]
    return [
        load_trial(broad_dir() / f"{name}.mat")
        for name in names
        if (broad_dir() / f"{name}.mat").exists()
    ]


def truth_of(trial) -> tuple[np.ndarray, np.ndarray]:
    ref = trial["opt_pos"]
    ok = np.all(np.isfinite(ref), axis=1)
    return ref - ref[ok][0], ok


def fitted_yaw(est, truth) -> np.ndarray:
    """est (n, 3) turned about up by the least-squares yaw onto truth."""
    h = est[:, :2].T @ truth[:, :2]
    turn = np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    c, s = np.cos(turn), np.sin(turn)
    turned = est.copy()
    turned[:, :2] = est[:, :2] @ np.array([[c, s], [-s, c]])
    return turned


def scores(trial, pos_m, pos_sd_m=None) -> tuple[float, float]:
    """(RMSE after the fitted yaw, share of samples inside the horizontal 2σ circle)."""
    truth, ok = truth_of(trial)
    est = (pos_m - pos_m[0])[ok]
    rmse = _rmse_fitted_yaw(est, truth[ok])
    if pos_sd_m is None:
        return rmse, float("nan")
    horizontal = np.linalg.norm((fitted_yaw(est, truth[ok]) - truth[ok])[:, :2], axis=1)
    return rmse, float(np.mean(horizontal <= 2.0 * np.asarray(pos_sd_m)[ok]))


def grid(trials) -> np.ndarray:
    """(trials, taus, walks, noises, 2): RMSE and 2σ share."""
    from imuscope.core.fusion import get_engine
    from imuscope.core.ins.rest_bounded import RestBoundedNoise, navigate
    from imuscope.core.motion.pipeline import process_block

    table = np.zeros((len(trials), len(TAUS_S), len(WALKS), len(NOISES), 2))
    for i, trial in enumerate(trials):
        for a, tau in enumerate(TAUS_S):
            r = process_block(
                trial["block"],
                engine=get_engine(f"smooth:tauAcc={tau}", offline=True),
                offline=True,
            )
            dt = np.r_[0.0, np.diff(r.time_s)]
            for b, walk in enumerate(WALKS):
                for c, noise in enumerate(NOISES):
                    run = navigate(
                        r.lin_acc_mps2,
                        dt,
                        r.stationary,
                        RestBoundedNoise(acc_noise=noise, bias_walk=walk),
                    )
                    table[i, a, b, c] = scores(trial, run.pos, run.pos_sd)
            print(
                f"  {trial['name'][:2]} tauAcc {tau:g} s: RMSE (m) over walk × noise "
                + "  ".join(
                    f"{table[i, a, b, c, 0]:.3f}"
                    for b in range(len(WALKS))
                    for c in range(len(NOISES))
                ),
                flush=True,
            )
    return table


def choose(table, rows, tau_index: int | None = None) -> tuple[int, int, int]:
    """(tau, walk, noise) indices chosen on the trials ``rows`` (module docstring, 2); with
    ``tau_index``, tauAcc is that one and only the walk and the noise are chosen."""
    rmse = table[rows, :, :, :, 0].mean(axis=0)  # (taus, walks, noises)
    if tau_index is None:
        a, b = np.unravel_index(np.argmin(rmse.min(axis=2)), rmse.shape[:2])
    else:
        a, b = tau_index, int(np.argmin(rmse[tau_index].min(axis=1)))
    coverage = table[rows, a, b, :, 1].mean(axis=0)
    c = int(np.argmin(np.abs(coverage - COVERAGE_2SIGMA_2D)))
    return int(a), int(b), c


def phases(moving) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.r_[0, moving.astype(int), 0]))
    return list(zip(edges[0::2], edges[1::2]))


def with_defaults(trials) -> list[str]:
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.motion.zupt import with_zupt_preset

    hand = with_zupt_preset(None, "hand")
    lines = [
        f"{'trial':<8}{'auto INS':>10}{'never':>9}{'smooth':>9}{'ZUPT int.':>11}{'INS 15 st.':>12}"
        f"{'2σ share':>10}   (RMSE m after a fitted yaw; peers as × auto)"
    ]
    charted = None
    totals = []
    for trial in trials:
        t0 = time.perf_counter()
        engine = get_engine("ins", offline=True)
        auto = process_block(trial["block"], engine=engine, offline=True)
        seconds = time.perf_counter() - t0
        rmse, share = scores(trial, auto.pos_m, auto.diagnostics["pos_sd_m"][:, 0])
        truth, ok = truth_of(trial)
        never = float(np.sqrt(np.mean(np.sum(truth[ok] ** 2, axis=1))))
        t0 = time.perf_counter()
        smooth = scores(trial, process_block(trial["block"], engine="smooth", offline=True).pos_m)[
            0
        ]
        smooth_s = time.perf_counter() - t0
        plain = scores(trial, process_block(trial["block"], engine="tuned").pos_m)[0]
        forced = scores(
            trial,
            process_block(
                trial["block"],
                engine=get_engine("ins", profile=hand, offline=True),
                offline=True,
                profile=hand,
            ).pos_m,
        )[0]
        totals.append([rmse, never, smooth, plain, forced])
        lines.append(
            f"{trial['name'][:2]:<8}{rmse:>10.3f}{never / rmse:>8.2f}×{smooth / rmse:>8.2f}×"
            f"{plain / rmse:>10.1f}×{forced / rmse:>11.1f}×{100 * share:>9.0f}%   "
            f"(never {never:.3f}, smooth {smooth:.3f}, ZUPT int. {plain:.2f}, INS 15 st. {forced:.2f} m; "
            f"auto {len(trial['block']) / seconds:,.0f} samples/s, smooth {len(trial['block']) / smooth_s:,.0f})"
        )
        lines.append(
            f"        {engine.choice_summary()['mounting']['kind']}: {engine.choice_summary()['mounting']['reason']}"
        )
        run = engine.rest_bounded_run
        t = trial["block"].time_s
        for number, (a, b) in enumerate(phases(trial["movement"]), 1):
            rest_after = slice(
                b + int(2 * trial["rate_hz"]), min(len(t), b + int(6 * trial["rate_hz"]))
            )
            lines.append(
                f"        phase {number} ({t[a]:.0f}–{t[b - 1]:.0f} s): pos sd {run.pos_sd[a]:.3f} → "
                f"{run.pos_sd[b - 1]:.3f} m (held at the rest after: {run.pos_sd[rest_after].mean():.3f}); "
                f"vel sd peak {run.vel_sd[a:b].max():.3f} m/s, at the rest after {run.vel_sd[rest_after].mean():.4f}"
            )
        if trial["name"].startswith("14"):
            charted = (trial, auto, run)
    mean = np.mean(totals, axis=0)
    lines.append(
        f"{'mean':<8}{mean[0]:>10.3f}{mean[1] / mean[0]:>8.2f}×{mean[2] / mean[0]:>8.2f}×"
        f"{mean[3] / mean[0]:>10.1f}×{mean[4] / mean[0]:>11.1f}×"
    )
    if charted is not None:
        lines.append(write_chart(*charted))
    return lines


def write_chart(trial, auto, run) -> str:
    from imuscope.core.analysis.svg_chart import Series, line_chart

    truth, ok = truth_of(trial)
    est = auto.pos_m - auto.pos_m[0]
    error = np.full(len(est), np.nan)
    error[ok] = np.linalg.norm((fitted_yaw(est[ok], truth[ok]) - truth[ok])[:, :2], axis=1)
    t = auto.time_s
    moving = trial["movement"].astype(float)
    top = float(np.nanmax(2 * run.pos_sd))
    position = line_chart(
        t,
        [
            Series("2σ", 2 * run.pos_sd, "#2a6fdb"),
            Series("error", error, "#e8514a"),
            Series("moving", moving * top, "#999", dashed=True),
        ],
        title=f"BROAD {trial['name'][:2]}: position 2σ, horizontal error",
        unit="m",
    )
    velocity = line_chart(
        t,
        [
            Series("1σ", run.vel_sd, "#2a6fdb"),
            Series("moving", moving * float(run.vel_sd.max()), "#999", dashed=True),
        ],
        title=f"BROAD {trial['name'][:2]}: velocity 1σ",
        unit="m/s",
    )
    for path, svg in zip(CHARTS, (position, velocity)):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(svg + "\n", encoding="utf-8")
    return "charts: " + ", ".join(str(path.relative_to(ROOT)) for path in CHARTS)


def physics_bound(seconds, samples=600, runs=4000, seed=0) -> dict:
    """1σ displacement error of one phase (m): {"free", "bounded"} (module docstring, 4)."""
    from imuscope.core.ins.noise import (
        ACC_WHITE_G_RTHZ_1056,
        GYRO_BIAS_WALK_DPS_PER_S_RTHZ,
        GYRO_WHITE_DPS_RTHZ_1056,
    )
    from imuscope.core.samples import GRAVITY_MPS2

    rng = np.random.default_rng(seed)
    dt = seconds / samples
    step = lambda density: rng.standard_normal((runs, samples)) * density * np.sqrt(dt)
    bias = np.cumsum(step(np.radians(GYRO_BIAS_WALK_DPS_PER_S_RTHZ)), axis=1)
    tilt = np.cumsum(bias * dt + step(np.radians(GYRO_WHITE_DPS_RTHZ_1056)), axis=1)
    vel = np.cumsum(GRAVITY_MPS2 * tilt * dt + step(ACC_WHITE_G_RTHZ_1056 * GRAVITY_MPS2), axis=1)
    pos = np.cumsum(vel * dt, axis=1)
    known = np.column_stack([tilt[:, -1], vel[:, -1], bias[:, -1]])  # what the rest after observes
    coef, *_ = np.linalg.lstsq(known, pos[:, -1], rcond=None)
    return {"free": float(np.std(pos[:, -1])), "bounded": float(np.std(pos[:, -1] - known @ coef))}


def gyro_tilt_drift(trial) -> list[float]:
    """Per motion phase: the angle (°) between the up of the bias-corrected gyro integrated from
    the rest before and the accelerometer's up at the rest after (module docstring, 4)."""
    from scipy.spatial.transform import Rotation

    gyr, acc, rate = trial["gyr"], trial["acc"], trial["rate_hz"]
    drifts = []
    for a, b in phases(trial["movement"]):
        before = slice(max(0, a - int(3 * rate)), a)
        after = slice(b + int(1 * rate), min(len(gyr), b + int(4 * rate)))
        bias = gyr[before].mean(axis=0)
        turn = Rotation.identity()
        for chunk in np.array_split(
            np.arange(a - 1, b + int(1 * rate)), 64
        ):  # sensor(then) → sensor(now)
            for k in chunk:
                turn = turn * Rotation.from_rotvec((gyr[k] - bias) / rate)
        up_before = acc[before].mean(axis=0)
        predicted = turn.inv().apply(
            up_before
        )  # the same world up, seen by the sensor after the phase
        measured = acc[after].mean(axis=0)
        cos = np.dot(predicted, measured) / (np.linalg.norm(predicted) * np.linalg.norm(measured))
        drifts.append(float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))))
    return drifts


# The tilt re-levelled at each rest (issue 24's second idea), measured in part 5 and not kept: it
# scores far worse than the smooth engine's tilt.
# Gravity removal with the tilt re-levelled at every rest and interpolated across each motion
# phase (hand-held logs with rests).
#
# The gyro's tilt error grows through a motion phase (about 1° a phase on BROAD); at the rests on
# both sides of it the accelerometer gives the true tilt. So: propagate the attitude with the gyro
# (its bias the mean rate of the rest before), measure at every rest sample the small world-frame
# rotation φ that makes the measured specific force point up, and across each motion phase take φ
# linear in time between its value at the last rest sample before and the first after. A tilt
# error that grows linearly (a constant gyro bias error) is removed exactly; what is left is its
# departure from a straight line.


def _levelling_rotvec(up_seen: np.ndarray) -> np.ndarray:
    """(n, 3) world-frame rotation vectors taking each unit ``up_seen`` (n, 3) onto +z."""
    axis = np.cross(up_seen, np.array([0.0, 0.0, 1.0]))
    sin = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(sin, up_seen[:, 2])
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(sin[:, None] > 1e-12, axis / sin[:, None], 0.0)
    return unit * angle[:, None]


def rest_levelled_lin_acc(
    quat0_wxyz, gyr_rps, acc_mps2, dt_s, rest
) -> tuple[np.ndarray, np.ndarray]:
    """(gravity-free acceleration ENU (n, 3) m/s², tilt correction φ (n, 3) rad) from the sensor's
    gyro (n, 3) rad/s and specific force (n, 3) m/s², the step ending at each sample dt_s (n,) s,
    the detected rest (n,) bool and the attitude sensor→ENU at the first sample (w, x, y, z).
    Without any rest, φ is zero (the gyro alone)."""
    from scipy.spatial.transform import Rotation

    from imuscope.core.samples import GRAVITY_MPS2

    gyr = np.nan_to_num(np.asarray(gyr_rps, float))
    acc = np.nan_to_num(np.asarray(acc_mps2, float))
    rest = np.asarray(rest, bool)
    n = len(gyr)
    bias = np.zeros(3)
    rotvecs = gyr.copy()
    edges = np.flatnonzero(np.diff(np.r_[0, rest.astype(int), 0]))
    for a, b in zip(edges[0::2], edges[1::2]):  # the bias of each rest holds until the next one
        bias = gyr[a:b].mean(axis=0)
        rotvecs[a:] = gyr[a:] - bias
    steps = Rotation.from_rotvec(rotvecs * np.asarray(dt_s, float)[:, None])
    w, x, y, z = np.asarray(quat0_wxyz, float)
    attitude = [Rotation.from_quat([x, y, z, w])]
    for k in range(1, n):  # sensor→world; a body-frame turn composes on the right
        attitude.append(attitude[-1] * steps[k])
    attitude = Rotation.concatenate(attitude)
    phi = np.zeros((n, 3))
    if rest.any():
        # at rest, the mean specific force of that rest seen through the gyro's attitude
        mean_force = np.zeros((n, 3))
        for a, b in zip(edges[0::2], edges[1::2]):
            mean_force[a:b] = acc[a:b].mean(axis=0)
        up = attitude[rest].apply(mean_force[rest])
        up /= np.linalg.norm(up, axis=1)[:, None]
        t = np.cumsum(np.asarray(dt_s, float))
        at_rest = np.flatnonzero(rest)
        levelling = _levelling_rotvec(up)
        for j in range(3):  # linear across each phase, held beyond the first and last rests
            phi[:, j] = np.interp(t, t[at_rest], levelling[:, j])
    corrected = Rotation.from_rotvec(phi) * attitude
    lin = corrected.apply(acc)
    lin[:, 2] -= GRAVITY_MPS2
    return lin, phi


def workspace_prior(trials) -> list[str]:
    """Part 5 (module docstring)."""
    from imuscope.core.fusion import get_engine
    from imuscope.core.ins.rest_bounded import RestBoundedNoise, navigate
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.samples import GRAVITY_MPS2

    reaches = (0.0,) + REACHES_M
    table = np.zeros((len(trials), len(reaches), 2))
    levelled = np.zeros((len(trials), 2))
    ends, nevers, lines = [], [], []
    for i, trial in enumerate(trials):
        engine = get_engine("ins:hand_reach_m=0", offline=True)
        r = process_block(trial["block"], engine=engine, offline=True)
        dt = np.r_[0.0, np.diff(r.time_s)]
        noise = RestBoundedNoise()
        runs = [
            navigate(r.lin_acc_mps2, dt, r.stationary, noise, reach_m=reach) for reach in reaches
        ]
        table[i] = [scores(trial, run.pos, run.pos_sd) for run in runs]
        ends.append(
            [
                (float(run.pos_sd[-1]), float(np.linalg.norm(run.pos[-1] - run.pos[0])))
                for run in runs
            ]
        )
        block = trial["block"]
        lin, _ = rest_levelled_lin_acc(
            r.quat[0], np.deg2rad(block.gyro_dps), block.acc_g * GRAVITY_MPS2, dt, r.stationary
        )
        levelled[i] = [
            scores(trial, navigate(lin, dt, r.stationary, noise, reach_m=reach).pos)[0]
            for reach in (0.0, 0.3)
        ]
        truth, ok = truth_of(trial)
        nevers.append(float(np.sqrt(np.mean(np.sum(truth[ok] ** 2, axis=1)))))
    lines.append(
        f"{'trial':<7}{'never':>8}{'old':>8}"
        + "".join(f"{f'reach {v:g}':>11}" for v in REACHES_M)
        + "   (RMSE m; old: no prior)"
    )
    for i, trial in enumerate(trials):
        lines.append(
            f"{trial['name'][:2]:<7}{nevers[i]:>8.3f}"
            + "".join(
                f"{v:>8.3f}" if j == 0 else f"{v:>11.3f}" for j, v in enumerate(table[i, :, 0])
            )
        )
        lines.append(
            f"{'':<7}{'2σ share':>8}"
            + "".join(
                f"{100 * v:>7.0f}%" if j == 0 else f"{100 * v:>10.0f}%"
                for j, v in enumerate(table[i, :, 1])
            )
        )
        lines.append(
            f"{'':<7}{'end sd/disp.':>8} " + "  ".join(f"{sd:.2f}/{d:.2f}" for sd, d in ends[i])
        )
    allowed = np.array([j for j, v in enumerate(reaches) if v >= SMALLEST_REACH_M])
    best = int(allowed[np.argmin(table[:, allowed, 0].mean(axis=0))])
    rest_spots = []
    for trial in trials:
        truth, ok = truth_of(trial)
        edges = np.flatnonzero(np.diff(np.r_[0, (~trial["movement"]).astype(int), 0]))
        rest_spots += [
            float(np.linalg.norm(truth[a:b][ok[a:b]].mean(axis=0)))
            for a, b in zip(edges[0::2], edges[1::2])
            if ok[a:b].any()
        ]
    lines.append(
        f"the truth's rests lie at most {1000 * max(rest_spots):.1f} mm from the start (the protocol's rest spot):"
        f" choices among reach ≥ {SMALLEST_REACH_M:g} m only"
    )
    lines.append(
        f"in-sample reach {reaches[best]:g} m: RMSE "
        + ", ".join(f"{v:.3f}" for v in table[:, best, 0])
        + f" m, mean {table[:, best, 0].mean():.3f} (never moved: mean {np.mean(nevers):.3f}; old: "
        f"{table[:, 0, 0].mean():.3f})"
    )
    held_out = []
    for i, trial in enumerate(trials):
        others = [j for j in range(len(trials)) if j != i]
        pick = int(allowed[np.argmin(table[np.ix_(others, allowed, [0])].mean(axis=0)[:, 0])])
        held_out.append(table[i, pick])
        lines.append(
            f"  held out {trial['name'][:2]}: reach {reaches[pick]:g} m → RMSE {table[i, pick, 0]:.3f} m "
            f"({table[i, pick, 0] / nevers[i]:.2f} × never moved, {table[i, pick, 0] / table[i, 0, 0]:.2f} × "
            f"old), 2σ share {100 * table[i, pick, 1]:.0f} %"
        )
    held_out = np.array(held_out)
    lines.append(
        f"  leave-one-out mean RMSE {held_out[:, 0].mean():.3f} m, worst {held_out[:, 0].max():.3f} m; "
        f"2σ share {100 * held_out[:, 1].mean():.0f} %"
    )
    lines.append(
        "tilt re-levelled at each rest, linear across each phase (rest_levelled_lin_acc, below: measured, not kept): RMSE "
        + ", ".join(f"{a:.3f}" for a in levelled[:, 0])
        + " m without the prior, "
        + ", ".join(f"{b:.3f}" for b in levelled[:, 1])
        + " m with reach 0.3 m"
    )
    return lines


def main() -> int:
    started = time.perf_counter()
    trials = trials_with_breaks()
    if not trials:
        print("(skipped: no BROAD trials with breaks found)")
        return 0
    print(f"BROAD trials with breaks: {', '.join(t['name'] for t in trials)}")
    print(
        "1. grid: tauAcc "
        + ", ".join(f"{v:g}" for v in TAUS_S)
        + " s; walk "
        + ", ".join(f"{v:g}" for v in WALKS)
        + " m/s²/√s; white "
        + ", ".join(f"{v:g}" for v in NOISES)
        + " m/s²/√Hz (walk-major)"
    )
    table = grid(trials)
    a, b, c = choose(table, list(range(len(trials))))
    print(
        f"in-sample choice: tauAcc {TAUS_S[a]:g} s, walk {WALKS[b]:g}, white {NOISES[c]:g}: RMSE "
        + ", ".join(f"{table[i, a, b, c, 0]:.3f}" for i in range(len(trials)))
        + f" m, mean {table[:, a, b, c, 0].mean():.3f}; 2σ share {100 * table[:, a, b, c, 1].mean():.0f} %"
    )
    print("2. leave-one-out")
    held_out = []
    for i, trial in enumerate(trials):
        a, b, c = choose(table, [j for j in range(len(trials)) if j != i])
        held_out.append(table[i, a, b, c])
        print(
            f"  held out {trial['name'][:2]}: tauAcc {TAUS_S[a]:g} s, walk {WALKS[b]:g}, white {NOISES[c]:g} → "
            f"RMSE {table[i, a, b, c, 0]:.3f} m, 2σ share {100 * table[i, a, b, c, 1]:.0f} %"
        )
    held_out = np.array(held_out)
    print(
        f"  leave-one-out mean RMSE {held_out[:, 0].mean():.3f} m, worst {held_out[:, 0].max():.3f} m; "
        f"2σ share {100 * held_out[:, 1].mean():.0f} % (calibrated: {100 * COVERAGE_2SIGMA_2D:.0f} %)"
    )
    from imuscope.core.fusion.imuscope_engines import SmoothEngine

    default_tau = next(p.default for p in SmoothEngine.parameters if p.name == "tauAcc")
    if default_tau in TAUS_S:
        fixed = TAUS_S.index(default_tau)
        held_out = []
        for i, trial in enumerate(trials):
            a, b, c = choose(table, [j for j in range(len(trials)) if j != i], fixed)
            held_out.append(table[i, a, b, c])
            print(
                f"  tauAcc the smooth default {default_tau:g} s, held out {trial['name'][:2]}: walk {WALKS[b]:g}, "
                f"white {NOISES[c]:g} → RMSE {table[i, a, b, c, 0]:.3f} m, 2σ share {100 * table[i, a, b, c, 1]:.0f} %"
            )
        held_out = np.array(held_out)
        a, b, c = choose(table, list(range(len(trials))), fixed)
        print(
            f"  tauAcc fixed, leave-one-out mean RMSE {held_out[:, 0].mean():.3f} m, worst {held_out[:, 0].max():.3f} m;"
            f" 2σ share {100 * held_out[:, 1].mean():.0f} %; on all: walk {WALKS[b]:g}, white {NOISES[c]:g}"
        )
    print("3. the defaults (imuscope process LOG, no flags)")
    print("\n".join(with_defaults(trials)))
    print("4. the physics bound: 1σ of one phase's displacement from the 1056's figures (m)")
    for seconds in (20.0, 25.0, 30.0):
        bound = physics_bound(seconds)
        print(
            f"  {seconds:.0f} s of motion: free {bound['free']:.3f}, bounded at both ends {bound['bounded']:.3f}"
        )
    from imuscope.core.ins.noise import GYRO_WHITE_DPS_RTHZ_1056

    for trial in trials:
        drifts = gyro_tilt_drift(trial)
        durations = [(b - a) / trial["rate_hz"] for a, b in phases(trial["movement"])]
        print(
            f"  {trial['name'][:2]}: the gyro's tilt at the rest after each phase, off by "
            + ", ".join(f"{d:.2f}°" for d in drifts)
            + " (the 1056's white noise alone: "
            + ", ".join(f"{GYRO_WHITE_DPS_RTHZ_1056 * np.sqrt(t):.3f}°" for t in durations)
            + ")"
        )
    print(
        "5. the hand-held workspace prior and the tilt re-levelled at each rest, beside the old variant"
    )
    print("\n".join(workspace_prior(trials)))
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
