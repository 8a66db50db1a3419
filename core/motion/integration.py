"""From attitude to motion: gravity removal, then velocity and position by the trapezoid rule.

All vectors in the world frame ENU; acceleration in m/s², velocity m/s, position m, time s. The
device's real per-sample Δt is used (time_s differences); Δt = 0 rows add nothing.

The report's own update (``dv = a·Δt; v += dv; p += v``) omits Δt in the position step, so its
position is off by a factor 1/Δt (×250 at 4 ms) — :func:`report_position_update` keeps it for
the test that shows it.
"""

from __future__ import annotations

import numpy as np


from imuscope.core.samples import GRAVITY_MPS2

GRAVITY_ENU_MPS2 = np.array([0.0, 0.0, GRAVITY_MPS2])


def linear_acceleration_enu(quat: np.ndarray, acc_g: np.ndarray) -> np.ndarray:
    """ENU acceleration without gravity, m/s² (N, 3), from attitudes (N, 4) sensor→ENU and specific
    force in g (N, 3): the specific force rotated into ENU, less standard gravity (up)."""
    from imuscope.core.fusion.quat_scan import rotate4

    world = rotate4(
        np.asarray(quat, dtype=float).T, np.asarray(acc_g, dtype=float).T
    )  # views, no copies
    world *= GRAVITY_MPS2
    world[2] -= GRAVITY_MPS2
    return world.T  # (N, 3) view of (3, N) memory: the integrators read it without copying


def trapezoid_increments(
    values: np.ndarray, dt_s: np.ndarray, previous: np.ndarray | None
) -> np.ndarray:
    """Per-sample increments 0.5·(x[i−1] + x[i])·Δt[i] (N, 3); the first uses ``previous``
    (the sample before the block) or, at the start of a run, contributes nothing."""
    values = np.asarray(values, dtype=float)
    inc = np.empty_like(values)
    if len(values) == 0:
        return inc
    np.add(values[1:], values[:-1], out=inc[1:])
    inc[0] = 0.0 if previous is None else values[0] + previous
    inc *= (0.5 * np.asarray(dt_s, dtype=float))[:, None]
    return inc


def trapezoid_increments_3n(
    values_3n: np.ndarray, dt_s: np.ndarray, previous: np.ndarray | None
) -> np.ndarray:
    """:func:`trapezoid_increments` in (3, N) layout (a new array)."""
    inc = np.empty_like(values_3n)
    if values_3n.shape[1] == 0:
        return inc
    np.add(values_3n[:, 1:], values_3n[:, :-1], out=inc[:, 1:])
    inc[:, 0] = 0.0 if previous is None else values_3n[:, 0] + previous
    inc *= 0.5 * np.asarray(dt_s, dtype=float)
    return inc


class TrapezoidIntegrator:
    """Running integral of a (N, 3) signal over blocks: ``integrate(values, dt_s) -> (N, 3)``.

    State: the last input sample and the last output (``get_state``/``set_state``), so blocks give
    the same result as one batch.
    """

    def __init__(self, initial=None):
        self.total = np.zeros(3) if initial is None else np.asarray(initial, dtype=float).copy()
        self.last_value: np.ndarray | None = None

    def integrate(self, values: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
        if len(values) == 0:
            return np.zeros((0, 3))
        # (3, N) layout: cumulative sums along contiguous rows are several times faster
        inc = trapezoid_increments_3n(
            np.ascontiguousarray(np.asarray(values, dtype=float).T), dt_s, self.last_value
        )
        inc[:, 0] += self.total  # the running sum starts from the total so far
        np.cumsum(inc, axis=1, out=inc)
        self.total = inc[:, -1].copy()
        self.last_value = np.asarray(values[-1], dtype=float).copy()
        return inc.T

    def get_state(self) -> dict:
        return {
            "total": self.total.tolist(),
            "last_value": None if self.last_value is None else self.last_value.tolist(),
        }

    def set_state(self, state: dict) -> None:
        self.total = np.asarray(state["total"], dtype=float)
        self.last_value = (
            None if state["last_value"] is None else np.asarray(state["last_value"], dtype=float)
        )


def integrate_trapezoid(values: np.ndarray, dt_s: np.ndarray, initial=None) -> np.ndarray:
    """One-shot cumulative trapezoid integral (N, 3), starting at ``initial`` (default 0)."""
    return TrapezoidIntegrator(initial).integrate(values, dt_s)


def report_position_update(acc_mps2: np.ndarray, dt_ms: float) -> np.ndarray:
    """The report's printed update ``dv = a/1000·Δt[ms]; v += dv; p += v`` (wrong: no ·Δt in p)."""
    v = np.zeros(3)
    p = np.zeros(3)
    out = np.empty_like(np.asarray(acc_mps2, dtype=float))
    for i, a in enumerate(acc_mps2):
        v = v + a / 1000.0 * dt_ms
        p = p + v
        out[i] = p
    return out
