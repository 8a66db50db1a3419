"""Hand-held navigation between rests: a Kalman filter and Rauch–Tung–Striebel smoother of the
translation, each motion phase bounded by the rests at both of its ends.

The 15-state INS (imuscope.core.ins.filter) leaves the tilt in motion to the gyro. On a foot that is
right: a stance every second re-levels it. Between the rests of a hand-held board 20–30 s apart
it is not: on the shared BROAD trials the gyro-propagated tilt drifts 0.5–1.5° within a phase
(bench_hand_rests), and each degree is 0.17 m/s² of false acceleration. An attitude filter whose
accelerometer correction holds the tilt in motion (the ``smooth`` engine, its ``tauAcc`` chosen
for this case by leave-one-out) is better there. So for this case the attitude comes from it, and
only the translation is filtered, per ENU axis (the three share one covariance):

    state x = (p, v, b): position m, velocity m/s, the acceleration error b (m/s², ENU: the
    tilt error × g plus the accelerometer bias, slowly varying)
    p ← p + vΔt + ½(a − b)Δt²      v ← v + (a − b)Δt      b ← b (random walk, ``bias_walk``)
    process noise: white acceleration of density ``acc_noise`` (m/s²/√Hz) on v

with a the gravity-free acceleration of the attitude filter. At detected rest two
pseudo-measurements: zero velocity (sd ``zero_velocity_sd``) and a − b = 0 (the board does not
accelerate: sd ``rest_acc_sd`` per sample), which estimates b at every rest. The smoother then
spreads each phase's velocity mismatch over the phase, so the phase is bounded at both ends.

The position's standard deviation grows through each motion phase and holds at each rest: a rest
observes the velocity and the acceleration error, never the position, so the uncertainty of a
phase's displacement stays. The velocity's collapses at each rest.

The hand-held workspace prior (``reach_m``): a board held in the hand stays within arm's reach of
where it started. At the first sample of each rest the position gets a weak pseudo-measurement
p = start with sd ``reach_m`` per axis — a Bayesian prior on where a hand-held board can be, not
a claim that it comes back to the same spot. While the inertial displacement is well inside the
reach it changes little; when the drift exceeds the reach the estimate shrinks toward the
workspace, and the position's sd stays bounded by about the reach instead of growing without end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RestBoundedNoise:
    """acc_noise m/s²/√Hz; bias_walk m/s³/√Hz; zero_velocity_sd m/s; rest_acc_sd m/s² (one
    sample); initial_bias_sd m/s²."""

    acc_noise: float = 0.01
    bias_walk: float = 1e-4
    zero_velocity_sd: float = 0.01
    rest_acc_sd: float = 0.05
    initial_bias_sd: float = 0.1


@dataclass
class RestBoundedRun:
    """pos (n, 3) m, vel (n, 3) m/s, acc_error (n, 3) m/s² (b), pos_sd / vel_sd (n,) m, m/s
    (the same on every axis); diverged_at: the sample the filter failed at, or None."""

    pos: np.ndarray
    vel: np.ndarray
    acc_error: np.ndarray
    pos_sd: np.ndarray
    vel_sd: np.ndarray
    diverged_at: int | None = None


def _loops(
    acc,
    dt,
    rest,
    prior,
    reach_var,
    q_acc,
    q_bias,
    zv_var,
    ra_var,
    b0_var,
    xs,
    ps,
    xp,
    pp,
    out_x,
    out_p,
):
    """Forward filter into xs/ps (filtered) and xp/pp (predicted), then the RTS pass into
    out_x/out_p. Shapes: acc (n, 3); x (n, 3 states, 3 axes); P (n, 3, 3). ``prior`` (n,) marks
    the samples where the workspace prior p = start (variance ``reach_var``) is applied.
    Returns the sample a covariance went wrong at (−1: none)."""
    n = acc.shape[0]
    x = np.zeros((3, 3))
    cov = np.zeros((3, 3))
    cov[0, 0], cov[1, 1], cov[2, 2] = 1e-8, 1e-4, b0_var
    for k in range(n):
        h = dt[k]
        if k > 0 and h > 0.0:
            f = np.array([[1.0, h, -0.5 * h * h], [0.0, 1.0, -h], [0.0, 0.0, 1.0]])
            x = f @ x
            for j in range(3):
                x[0, j] += 0.5 * h * h * acc[k, j]
                x[1, j] += h * acc[k, j]
            cov = f @ cov @ f.T
            cov[0, 0] += q_acc * h * h * h / 3.0
            cov[0, 1] += q_acc * h * h / 2.0
            cov[1, 0] += q_acc * h * h / 2.0
            cov[1, 1] += q_acc * h
            cov[2, 2] += q_bias * h
        xp[k] = x
        pp[k] = cov
        if rest[k]:
            # z = (v, a) = (0, a_k): H rows (0 1 0) and (0 0 1), independent noise
            hm = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            r = np.array([[zv_var, 0.0], [0.0, ra_var]])
            s = hm @ cov @ hm.T + r
            gain = cov @ hm.T @ np.linalg.inv(s)
            for j in range(3):
                innovation = np.array([-x[1, j], acc[k, j] - x[2, j]])
                x[:, j] = x[:, j] + gain @ innovation
            ikh = np.eye(3) - gain @ hm
            cov = ikh @ cov @ ikh.T + gain @ r @ gain.T
            cov = 0.5 * (cov + cov.T)
        if prior[k]:
            # the workspace prior, z = p = 0 (the start) with variance reach_var: H = (1 0 0)
            s_p = cov[0, 0] + reach_var
            gain_p = cov[:, 0] / s_p
            for j in range(3):
                x[:, j] = x[:, j] - gain_p * x[0, j]
            cov = cov - np.outer(gain_p, cov[0, :])
            cov = 0.5 * (cov + cov.T)
        if not (
            np.all(np.isfinite(x))
            and cov[0, 0] >= 0.0
            and cov[1, 1] >= 0.0
            and cov[2, 2] >= 0.0
            and np.isfinite(cov[0, 0])
        ):
            return k
        xs[k] = x
        ps[k] = cov
    out_x[n - 1] = xs[n - 1]
    out_p[n - 1] = ps[n - 1]
    for k in range(n - 2, -1, -1):
        h = dt[k + 1]
        f = np.array([[1.0, h, -0.5 * h * h], [0.0, 1.0, -h], [0.0, 0.0, 1.0]])
        c = ps[k] @ f.T @ np.linalg.inv(pp[k + 1])
        out_x[k] = xs[k] + c @ (out_x[k + 1] - xp[k + 1])
        out_p[k] = ps[k] + c @ (out_p[k + 1] - pp[k + 1]) @ c.T
    return -1


_COMPILED = None


def _kernel():
    """The loops compiled by numba when it is there (as imuscope.core.ins.kernel), else as Python."""
    global _COMPILED
    if _COMPILED is None:
        import os

        _COMPILED = _loops
        if not os.environ.get("IMUSCOPE_NO_NUMBA"):
            try:
                import numba

                _COMPILED = numba.njit(cache=True, nogil=True)(_loops)
            except ImportError:
                pass
    return _COMPILED


def rest_starts(rest) -> np.ndarray:
    """(n,) bool: the first sample of each rest that follows motion (where the workspace prior
    is applied: once per rest, since its error is one and the same for the whole rest)."""
    rest = np.asarray(rest, bool)
    return rest & ~np.r_[True, rest[:-1]]


def navigate(
    lin_acc_enu_mps2, dt_s, rest, noise: RestBoundedNoise = RestBoundedNoise(), reach_m: float = 0.0
) -> RestBoundedRun:
    """The smoothed translation of n samples: lin_acc_enu_mps2 (n, 3) the gravity-free
    acceleration, ENU, m/s²; dt_s (n,) the step ending at each sample (the first: 0), s; rest
    (n,) bool detected rest. Starts at the origin, at rest. ``reach_m`` > 0: the hand-held
    workspace prior (module docstring), the position ~ N(start, reach_m²) per axis at the start
    of each rest; 0: none."""
    acc = np.ascontiguousarray(np.nan_to_num(np.asarray(lin_acc_enu_mps2, float)))
    dt = np.ascontiguousarray(np.asarray(dt_s, float))
    rest = np.ascontiguousarray(np.asarray(rest, bool))
    n = len(dt)
    xs, xp, out_x = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    ps, pp, out_p = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    if n == 0:
        return RestBoundedRun(
            np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0)
        )
    prior = np.ascontiguousarray(rest_starts(rest) if reach_m > 0 else np.zeros(n, bool))
    failed = _kernel()(
        acc,
        dt,
        rest,
        prior,
        float(reach_m) ** 2,
        noise.acc_noise**2,
        noise.bias_walk**2,
        noise.zero_velocity_sd**2,
        noise.rest_acc_sd**2,
        noise.initial_bias_sd**2,
        xs,
        ps,
        xp,
        pp,
        out_x,
        out_p,
    )
    if failed >= 0:  # the filter alone up to there, nothing after: the caller falls back
        return RestBoundedRun(
            xs[:failed, 0],
            xs[:failed, 1],
            xs[:failed, 2],
            np.sqrt(ps[:failed, 0, 0]),
            np.sqrt(ps[:failed, 1, 1]),
            diverged_at=int(failed),
        )
    return RestBoundedRun(
        out_x[:, 0].copy(),
        out_x[:, 1].copy(),
        out_x[:, 2].copy(),
        np.sqrt(np.maximum(out_p[:, 0, 0], 0.0)),
        np.sqrt(np.maximum(out_p[:, 1, 1], 0.0)),
    )
