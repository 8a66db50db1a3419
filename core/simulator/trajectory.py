"""Smooth ground-truth trajectories: attitude (roll, pitch, yaw) and position (E, N, U) over time.

A trajectory is a constant start pose plus a sum of components, each active in a time window and
given in closed form with its first and second derivatives, so the simulated sensors are exact:
no numerical differentiation anywhere. Every component has zero first and second derivative at
its window's ends, so the sum is twice continuously differentiable.

Channels: 0 roll, 1 pitch, 2 yaw (radians, ZYX order: q = Rz(yaw)·Ry(pitch)·Rx(roll), sensor→ENU),
3 East, 4 North, 5 Up (metres).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.frames import quat_from_axis_angle, quat_multiply

ROLL, PITCH, YAW, EAST, NORTH, UP = range(6)


def min_jerk(tau: np.ndarray):
    """s, ds/dτ, d²s/dτ² of the minimum-jerk ramp 10τ³ − 15τ⁴ + 6τ⁵ (0 → 1, flat at both ends)."""
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


def bump(tau: np.ndarray):
    """b, db/dτ, d²b/dτ² of 64·τ³(1−τ)³: 0 at both ends with flat derivatives, peak 1 at τ = ½."""
    u = tau * (1 - tau)
    b = 64 * u**3
    db = 192 * u**2 * (1 - 2 * tau)
    ddb = 384 * u * (1 - 2 * tau) ** 2 - 384 * u**2
    return b, db, ddb


@dataclass(frozen=True)
class Ramp:
    """Channel moves by ``delta`` from t0 to t1 along a minimum-jerk ramp, then stays there."""

    channel: int
    t0: float
    t1: float
    delta: float

    def add_to(self, t, value, d1, d2):
        span = self.t1 - self.t0
        lo, hi = np.searchsorted(t, [self.t0, self.t1])
        tau = (t[lo:hi] - self.t0) / span
        s, ds, dds = min_jerk(tau)
        value[lo:hi, self.channel] += self.delta * s
        d1[lo:hi, self.channel] += self.delta * ds / span
        d2[lo:hi, self.channel] += self.delta * dds / span**2
        value[hi:, self.channel] += self.delta


@dataclass(frozen=True)
class Bump:
    """Channel rises by ``height`` and comes back within t0..t1 (a foot lift, a pitch swing)."""

    channel: int
    t0: float
    t1: float
    height: float

    def add_to(self, t, value, d1, d2):
        span = self.t1 - self.t0
        lo, hi = np.searchsorted(t, [self.t0, self.t1])
        tau = (t[lo:hi] - self.t0) / span
        b, db, ddb = bump(tau)
        value[lo:hi, self.channel] += self.height * b
        d1[lo:hi, self.channel] += self.height * db / span
        d2[lo:hi, self.channel] += self.height * ddb / span**2


@dataclass(frozen=True)
class Wave:
    """amplitude·w(t)·sin(2π f (t − t0) + phase) inside t0..t1, with a smooth envelope w.

    The envelope rises over ``ramp_s`` with the minimum-jerk ramp and falls the same way, so the
    wave starts and ends at rest with continuous derivatives.
    """

    channel: int
    t0: float
    t1: float
    amplitude: float
    frequency_hz: float
    phase_rad: float = 0.0
    ramp_s: float = 1.0

    def add_to(self, t, value, d1, d2):
        lo, hi = np.searchsorted(t, [self.t0, self.t1])
        x = t[lo:hi] - self.t0
        ramp = min(self.ramp_s, 0.5 * (self.t1 - self.t0))
        # envelope: up-ramp · down-ramp (each 1 outside its own ramp)
        up, dup, ddup = min_jerk(np.clip(x / ramp, 0, 1))
        down, ddown, dddown = min_jerk(np.clip((self.t1 - self.t0 - x) / ramp, 0, 1))
        w = up * down
        dw = (dup * down - up * ddown) / ramp
        ddw = (ddup * down - 2 * dup * ddown + up * dddown) / ramp**2
        omega = 2 * np.pi * self.frequency_hz
        sin = np.sin(omega * x + self.phase_rad)
        cos = np.cos(omega * x + self.phase_rad)
        a = self.amplitude
        value[lo:hi, self.channel] += a * w * sin
        d1[lo:hi, self.channel] += a * (dw * sin + w * omega * cos)
        d2[lo:hi, self.channel] += a * (ddw * sin + 2 * dw * omega * cos - w * omega**2 * sin)


@dataclass
class TruthSamples:
    """Ground truth at given times. Angles in rad, positions in m, ENU."""

    time_s: np.ndarray
    quat: np.ndarray  # (N, 4) sensor→ENU, w-first
    body_rate_radps: np.ndarray  # (N, 3) angular rate in the sensor frame
    pos_m: np.ndarray  # (N, 3)
    vel_mps: np.ndarray  # (N, 3)
    acc_mps2: np.ndarray  # (N, 3) kinematic acceleration (no gravity)
    moving: np.ndarray  # (N,) bool


class Trajectory:
    """Start pose + components; periodic with period ``duration_s`` (scenarios end where they start)."""

    def __init__(self, duration_s: float, start_pose, components, periodic: bool = True):
        self.duration_s = float(duration_s)
        self.start_pose = np.asarray(start_pose, dtype=float).reshape(6)
        self.components = list(components)
        self.periodic = periodic

    def channels(self, t: np.ndarray):
        """(value, d/dt, d²/dt²) of the six channels at sorted times t within one period."""
        n = t.shape[0]
        value = np.tile(self.start_pose, (n, 1))
        d1 = np.zeros((n, 6))
        d2 = np.zeros((n, 6))
        if n == 0:
            return value, d1, d2
        first, last = t[0], t[-1]
        for component in self.components:
            if last < component.t0:
                continue  # not started yet: contributes nothing
            if first >= component.t1:
                # finished: only a ramp leaves something behind (its final offset)
                if isinstance(component, Ramp):
                    value[:, component.channel] += component.delta
                continue
            component.add_to(t, value, d1, d2)
        return value, d1, d2

    def evaluate(self, time_s: np.ndarray) -> TruthSamples:
        """Ground truth at sorted times (s). Beyond the duration the motion repeats."""
        time_s = np.asarray(time_s, dtype=float)
        if self.periodic and self.duration_s > 0:
            local = np.mod(time_s, self.duration_s)
        else:
            local = np.minimum(time_s, self.duration_s)
        value = np.empty((time_s.shape[0], 6))
        d1 = np.empty_like(value)
        d2 = np.empty_like(value)
        # local time is sorted within each period; evaluate period by period
        breaks = np.flatnonzero(np.diff(local) < 0) + 1
        for piece in np.split(np.arange(time_s.shape[0]), breaks):
            if piece.size:
                v, a, b = self.channels(local[piece])
                value[piece], d1[piece], d2[piece] = v, a, b
        return self._truth(time_s, value, d1, d2)

    @staticmethod
    def _truth(time_s, value, d1, d2) -> TruthSamples:
        roll, pitch, yaw = value[:, ROLL], value[:, PITCH], value[:, YAW]
        droll, dpitch, dyaw = d1[:, ROLL], d1[:, PITCH], d1[:, YAW]
        quat = euler_zyx_to_quat(roll, pitch, yaw)
        # Body rate of R = Rz(yaw)·Ry(pitch)·Rx(roll), from the Euler-angle rates (closed form).
        sr, cr = np.sin(roll), np.cos(roll)
        sp, cp = np.sin(pitch), np.cos(pitch)
        body_rate = np.column_stack(
            [
                droll - dyaw * sp,
                dpitch * cr + dyaw * sr * cp,
                -dpitch * sr + dyaw * cr * cp,
            ]
        )
        moving = (np.abs(d1).max(axis=1) > 1e-9) | (np.abs(d2).max(axis=1) > 1e-9)
        return TruthSamples(
            time_s, quat, body_rate, value[:, 3:].copy(), d1[:, 3:].copy(), d2[:, 3:].copy(), moving
        )


def euler_zyx_to_quat(roll, pitch, yaw) -> np.ndarray:
    """q = Rz(yaw)·Ry(pitch)·Rx(roll), sensor→ENU, w-first, (N, 4)."""
    qz = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw)
    qy = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), pitch)
    qx = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), roll)
    return quat_multiply(quat_multiply(qz, qy), qx)
