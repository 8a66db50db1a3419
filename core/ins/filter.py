"""Error-state Kalman filter INS with zero-velocity updates, and its Rauch–Tung–Striebel smoother.

The method is the foot-mounted INS of Foxlin ("Pedestrian tracking with shoe-mounted inertial
sensors", IEEE CG&A 2005) in the form of Skog et al. 2010 and the OpenShoe / PyShoe papers,
written out here from those descriptions:

*Nominal state* (strapdown mechanisation at the sensor rate, world frame ENU): position ``p``
(m), velocity ``v`` (m/s), attitude ``R`` (sensor→ENU rotation matrix), accelerometer bias
``b_a`` (m/s²) and gyro bias ``b_g`` (rad/s)::

    R ← R · Exp((ω − b_g)·Δt)       f = R·(a − b_a)       v ← v + (f − g)·Δt       p ← p + v·Δt + ½(f − g)·Δt²

*Error state* (15): ``δp, δv, δθ, δb_a, δb_g``; the attitude error is a small rotation in the
world frame (``R_true = Exp(δθ)·R``), so the heading error is its third component. Its
transition over one step::

    δp' = δv        δv' = −[f]× δθ − R δb_a        δθ' = −R δb_g        δb_a' = δb_g' = 0 (random walks)

with white accelerometer and gyro noise (densities in the params) and bias random walks as
process noise; the velocity's and the attitude's densities grow with each sample's dynamics
(``dynamic_acc_noise`` × | ‖f‖ − g |, ``dynamic_gyro_noise`` × ‖ω‖: scale-factor, misalignment
and lever-arm errors are proportional to the motion, and a constant density that suits a walk
is far too sure of itself on a running foot).

The strapdown step turns the specific force read at sample k by the attitude at k (after that
step's rotation), not by the one a step before: in a foot's swing the attitude turns ~3° a step
at 200 Hz, and the one-step lag stretched or shrank every stride.

*Pseudo-measurements* at detected rest: zero velocity (``v = 0``, sd ``zero_velocity_sd``),
optionally zero angular rate (``ω − b_g = 0``, sd ``zero_rate_sd``); while the compass is
undisturbed, the heading of the horizontal magnetic field (sd ``heading_sd``); on a foot, at
the end of each stance, its *height*: the same as at the end of the stance before (sd
``stance_height_sd``; a change beyond ``stance_height_gate_m`` is a stair or a kerb, a new floor,
and not updated) — heights are unobservable from zero velocity alone, and a foot INS climbs or
sinks a few centimetres a stride without it; optionally, in
low-dynamics motion (a hand-held board carried slowly), *level*: the horizontal specific force
is zero (sd ``level_sd``, the accelerations allowed), which observes the tilt as an AHRS's
accelerometer correction does — without it, 20–30 s of hand-held motion leave the tilt to the
gyro alone, and 1° of tilt is 0.17 m/s² of false acceleration. Updates in
Joseph form, so the covariance stays symmetric and positive definite.

*Smoother* (Rauch–Tung–Striebel, offline): ``C_k = P_k Fᵀ (P⁻_{k+1})⁻¹``, the smoothed error
``δx_k = C_k (x^s_{k+1} ⊖ x⁻_{k+1})`` injected into the filtered state, and
``P^s_k = P_k + C_k (P^s_{k+1} − P⁻_{k+1}) C_kᵀ``. Storing a 15×15 covariance per sample would
take 1.8 kB a sample (1.6 GB for an hour at 250 Hz); instead the filtered covariance is kept
every ``CHECKPOINT_SAMPLES`` samples and recomputed block by block in the backward pass from the
stored nominal states and the record of which updates were made — the covariance recursion
does not depend on the measured values, only on the states and the update pattern, so the
recomputed covariances are the forward ones, bit for bit.

A filter that diverges (non-finite state or covariance, a negative variance) stops at that
sample; the engine (imuscope.core.ins.engine) restarts it there from rest and flags the samples.

The loops are in ``imuscope.core.ins.kernel`` (compiled by numba when it is installed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.samples import GRAVITY_MPS2

CHECKPOINT_SAMPLES = 512
GRAVITY_ENU = np.array([0.0, 0.0, -GRAVITY_MPS2])  # the acceleration of gravity, ENU (down)
N_STATES = 15
P_, V_, TH_, BA_, BG_ = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15)
LARGEST_SD = 1e6  # m, m/s, rad…: a standard deviation beyond this is a filter gone astray


@dataclass(frozen=True)
class FilterNoise:
    """The filter's noise model, SI units (the engine's parameters convert to these).

    acc_noise      accelerometer white noise density, m/s²/√Hz
    gyro_noise     gyro white noise density, rad/s/√Hz
    acc_bias_walk  accelerometer bias random walk, m/s³/√Hz
    gyro_bias_walk gyro bias random walk, rad/s²/√Hz
    zero_velocity_sd  sd of a zero-velocity pseudo-measurement, m/s
    zero_rate_sd      sd of a zero-angular-rate pseudo-measurement, rad/s (inf: none)
    heading_sd        sd of a compass heading, rad (inf: no compass)
    level_sd          sd of the level pseudo-measurement in low-dynamics motion (the horizontal
                      specific force is zero), m/s² (inf: none)
    initial_sd     (15,) sd of the initial error state (position, velocity, attitude, biases)
    stance_height_sd  sd of the stance height pseudo-measurement: at the end of each stance the
                      foot is at the height of the previous stance's end, m (inf: none)
    stance_height_gate_m  a stance more than this above or below the last is a new floor (a
                      stair, a kerb): no update there, m
    dynamic_acc_noise   velocity noise density per m/s² of |‖f‖ − g| (impacts, hard swings:
                        scale-factor and misalignment errors, unmodelled lever-arm motion), √s
    dynamic_gyro_noise  attitude noise density per rad/s of ‖ω‖ (gyro scale factor and
                        misalignment, coning), √s
    """

    acc_noise: float
    gyro_noise: float
    acc_bias_walk: float
    gyro_bias_walk: float
    zero_velocity_sd: float
    zero_rate_sd: float
    heading_sd: float
    initial_sd: tuple
    level_sd: float = float("inf")
    stance_height_sd: float = float("inf")
    stance_height_gate_m: float = 0.08
    dynamic_acc_noise: float = 0.0
    dynamic_gyro_noise: float = 0.0


def rotation_exp(phi) -> np.ndarray:
    """Rotation matrix of the rotation vector ``phi`` (rad), by Rodrigues' formula."""
    from imuscope.core.ins.kernel import _exp

    return _exp(np.asarray(phi, dtype=float))


def rotation_log(rot) -> np.ndarray:
    """Rotation vector (rad) of a rotation matrix (angles below π)."""
    from imuscope.core.ins.kernel import _log

    return _log(np.asarray(rot, dtype=float))


@dataclass
class FilterRun:
    """What the forward pass leaves for the smoother and the results, n samples.

    pos (n, 3) m, vel (n, 3) m/s, rot (n, 3, 3) sensor→ENU, acc_bias (n, 3) m/s², gyro_bias
    (n, 3) rad/s: the filtered state after each sample's updates; pos_var (n, 3) m²: the
    position's variances; update_kind (n,) bit mask (1 zero velocity, 2 zero rate, 4 heading,
    8 level, 16 stance height);
    checkpoints (n // checkpoint_samples + 1, 15, 15): the filtered covariance at every
    checkpoint_samples-th sample. diverged_at: the sample at which the filter failed (None).
    """

    pos: np.ndarray
    vel: np.ndarray
    rot: np.ndarray
    acc_bias: np.ndarray
    gyro_bias: np.ndarray
    pos_var: np.ndarray
    update_kind: np.ndarray
    checkpoints: np.ndarray
    level_force: np.ndarray = None
    diverged_at: int | None = None
    checkpoint_samples: int = CHECKPOINT_SAMPLES

    def __len__(self) -> int:
        return int(self.pos.shape[0])


ZERO_VELOCITY, ZERO_RATE, HEADING = 1, 2, 4


def _density2(noise: FilterNoise) -> np.ndarray:
    q = np.zeros(N_STATES)
    q[V_], q[TH_] = noise.acc_noise**2, noise.gyro_noise**2
    q[BA_], q[BG_] = noise.acc_bias_walk**2, noise.gyro_bias_walk**2
    return q


def dynamic_process_noise(acc_mps2, gyro_radps, noise: FilterNoise) -> np.ndarray:
    """(n, 2) the velocity (m²/s³) and attitude (rad²/s) densities² added at each sample, grown
    with the sample's dynamics: running makes errors a constant density cannot hold (module
    docstring of imuscope.core.ins.filter; the coefficients in FilterNoise)."""
    acc, gyro = np.asarray(acc_mps2, float), np.asarray(gyro_radps, float)
    out = np.zeros((len(acc), 2))
    if noise.dynamic_acc_noise > 0:
        out[:, 0] = (
            noise.dynamic_acc_noise * np.abs(np.linalg.norm(acc, axis=1) - GRAVITY_MPS2)
        ) ** 2
    if noise.dynamic_gyro_noise > 0:
        out[:, 1] = (noise.dynamic_gyro_noise * np.linalg.norm(gyro, axis=1)) ** 2
    return np.ascontiguousarray(np.nan_to_num(out))


def _measurement_var(noise: FilterNoise) -> np.ndarray:
    return np.array(
        [
            noise.zero_velocity_sd**2,
            noise.zero_rate_sd**2,
            noise.heading_sd**2,
            noise.level_sd**2,
            noise.stance_height_sd**2,
            noise.stance_height_gate_m,
        ]
    )


def forward(
    acc_mps2,
    gyro_radps,
    dt_s,
    zero_velocity,
    zero_rate,
    noise: FilterNoise,
    rot0,
    gyro_bias0=None,
    mag=None,
    heading_ok=None,
    level_ok=None,
    checkpoint_samples: int = CHECKPOINT_SAMPLES,
) -> FilterRun:
    """The filter over n samples.

    acc_mps2 (n, 3) specific force, sensor frame, m/s²; gyro_radps (n, 3) rad/s; dt_s (n,) the
    step that ends at each sample (the first: 0); zero_velocity, zero_rate (n,) bool: where
    those pseudo-measurements apply; mag (n, 3) the magnetic field, sensor frame (any unit) and
    heading_ok (n,) bool where its heading is to be used (None: no compass); rot0 (3, 3) the
    initial attitude; gyro_bias0 (3,) rad/s the initial gyro bias; level_ok (n,) bool where the
    level pseudo-measurement applies (None: nowhere).
    """
    from imuscope.core.ins.kernel import kernels

    n = len(dt_s)
    f64 = lambda a, shape: np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), shape))
    acc, gyro, dt = f64(acc_mps2, (n, 3)), f64(gyro_radps, (n, 3)), f64(dt_s, (n,))
    if mag is None or heading_ok is None:
        mag, heading_ok = np.zeros((n, 3)), np.zeros(n, bool)
    mag = np.ascontiguousarray(np.nan_to_num(np.asarray(mag, dtype=float)))
    out = {
        "pos": np.zeros((n, 3)),
        "vel": np.zeros((n, 3)),
        "rot": np.zeros((n, 3, 3)),
        "acc_bias": np.zeros((n, 3)),
        "gyro_bias": np.zeros((n, 3)),
        "pos_var": np.zeros((n, 3)),
    }
    kinds = np.zeros(n, np.int64)
    level_f = np.zeros((n, 3))
    level_ok = np.zeros(n, bool) if level_ok is None else np.ascontiguousarray(level_ok, dtype=bool)
    checkpoints = np.zeros((n // checkpoint_samples + 1, N_STATES, N_STATES))
    bias0 = np.zeros(3) if gyro_bias0 is None else np.asarray(gyro_bias0, dtype=float)
    diverged = kernels()["forward"](
        acc,
        gyro,
        dt,
        np.ascontiguousarray(zero_velocity, dtype=bool),
        np.ascontiguousarray(zero_rate, dtype=bool),
        mag,
        np.ascontiguousarray(heading_ok, dtype=bool),
        level_ok,
        _density2(noise),
        dynamic_process_noise(acc, gyro, noise),
        _measurement_var(noise),
        np.ascontiguousarray(rot0, dtype=float),
        bias0.copy(),
        np.diag(np.asarray(noise.initial_sd, float) ** 2),
        int(checkpoint_samples),
        LARGEST_SD**2,
        out["pos"],
        out["vel"],
        out["rot"],
        out["acc_bias"],
        out["gyro_bias"],
        out["pos_var"],
        kinds,
        level_f,
        checkpoints,
    )
    good = n if diverged < 0 else int(diverged)
    return FilterRun(
        **{k: v[:good] for k, v in out.items()},
        update_kind=kinds[:good],
        level_force=level_f[:good],
        checkpoints=checkpoints[: (good - 1) // checkpoint_samples + 1]
        if good
        else checkpoints[:0],
        diverged_at=None if diverged < 0 else good,
        checkpoint_samples=checkpoint_samples,
    )


@dataclass
class SmoothedRun:
    """The smoothed states of every sample: pos (n, 3) m, vel (n, 3) m/s, rot (n, 3, 3),
    acc_bias (n, 3) m/s², gyro_bias (n, 3) rad/s, pos_var (n, 3) m²."""

    pos: np.ndarray
    vel: np.ndarray
    rot: np.ndarray
    acc_bias: np.ndarray
    gyro_bias: np.ndarray
    pos_var: np.ndarray


def smooth(run: FilterRun, acc_mps2, gyro_radps, dt_s, noise: FilterNoise) -> SmoothedRun:
    """The Rauch–Tung–Striebel smoother over a forward ``run`` (see the module docstring)."""
    from imuscope.core.ins.kernel import kernels

    n = len(run)
    result = SmoothedRun(
        run.pos.copy(),
        run.vel.copy(),
        run.rot.copy(),
        run.acc_bias.copy(),
        run.gyro_bias.copy(),
        run.pos_var.copy(),
    )
    if n < 2:
        return result
    f64 = lambda a: np.ascontiguousarray(np.asarray(a, dtype=float)[:n])
    acc, gyro = f64(acc_mps2), f64(gyro_radps)
    kernels()["smooth"](
        acc,
        gyro,
        f64(dt_s),
        _density2(noise),
        dynamic_process_noise(acc, gyro, noise),
        _measurement_var(noise),
        int(run.checkpoint_samples),
        run.update_kind,
        run.level_force,
        run.checkpoints,
        run.pos,
        run.vel,
        run.rot,
        run.acc_bias,
        run.gyro_bias,
        result.pos,
        result.vel,
        result.rot,
        result.acc_bias,
        result.gyro_bias,
        result.pos_var,
    )
    return result
