"""The streaming pipeline's motion step through the compiled ``core._motionkernel``, when built.

    motion = compiled_motion(quat, lin, acc_g, gyro_dps, dt_s, zupt, detector, velocity, position, interval_s)

Gravity removal, the stationary detector, the velocity reset at rest and the position, all of a
block in one pass without the GIL, on the pipeline's own state objects (``StationaryDetector``,
``CausalZupt``, ``TrapezoidIntegrator``: read, then updated as their numpy methods would). The
same float operations in the same order as those methods, so the results are theirs bit for bit;
~10 ns a sample against ~75 for the numpy passes. ``None`` when the extension was not built
(no C compiler at install): the caller then runs the numpy methods.
"""

from __future__ import annotations

import numpy as np

from core.samples import GRAVITY_MPS2

try:
    from core import _motionkernel
except ImportError:  # pragma: no cover - only where no C compiler was at hand
    _motionkernel = None


def kernel_available() -> bool:
    return _motionkernel is not None


def compiled_motion(quat, lin, acc_g, gyro_dps, dt_s, zupt: bool, detector, velocity, position, interval_s: float):
    """(lin (n, 3), stationary (n,), velocity (n, 3), position (n, 3)), or None without the kernel.
    ``lin``: the engine's own gravity-free acceleration, or None to compute it from ``quat``."""
    if _motionkernel is None:
        return None
    n = len(dt_s)
    params = detector.params
    if detector.window_samples is None:
        detector.window_samples = max(1, int(round(params.window_s / interval_s)))
    limits = np.array([GRAVITY_MPS2, (1.0 - params.acc_tolerance_g) ** 2, (1.0 + params.acc_tolerance_g) ** 2,
                       params.gyro_threshold_dps**2, detector.window_samples], dtype=float)
    last_acc, last_velocity = velocity.last_acc, position.last_value
    carry = np.array([detector.run, *velocity.velocity, last_acc is not None, *(np.zeros(3) if last_acc is None else last_acc),
                      *position.total, last_velocity is not None, *(np.zeros(3) if last_velocity is None else last_velocity)],
                     dtype=float)
    lin_out, stationary = np.empty((n, 3)), np.empty(n, bool)
    velocity_out, position_out = np.empty((n, 3)), np.empty((n, 3))
    contiguous = lambda a: None if a is None else np.ascontiguousarray(a, dtype=float)
    _motionkernel.causal_motion(contiguous(quat) if lin is None else None, contiguous(lin), contiguous(acc_g),
                                contiguous(gyro_dps), contiguous(dt_s), bool(zupt), limits, carry,
                                lin_out, stationary, velocity_out, position_out)
    if zupt:
        detector.run = int(carry[0])
    if n:
        velocity.velocity, velocity.last_acc = carry[1:4].copy(), carry[5:8].copy()
        position.total, position.last_value = carry[8:11].copy(), carry[12:15].copy()
    return lin_out, stationary, velocity_out, position_out
