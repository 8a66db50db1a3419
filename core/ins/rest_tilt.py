"""Gravity removal with the tilt re-levelled at every rest and interpolated across each motion
phase (hand-held logs with rests).

The gyro's tilt error grows through a motion phase (about 1° a phase on BROAD); at the rests on
both sides of it the accelerometer gives the true tilt. So: propagate the attitude with the gyro
(its bias the mean rate of the rest before), measure at every rest sample the small world-frame
rotation φ that makes the measured specific force point up, and across each motion phase take φ
linear in time between its value at the last rest sample before and the first after. A tilt
error that grows linearly (a constant gyro bias error) is removed exactly; what is left is its
departure from a straight line.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from core.samples import GRAVITY_MPS2


def _levelling_rotvec(up_seen: np.ndarray) -> np.ndarray:
    """(n, 3) world-frame rotation vectors taking each unit ``up_seen`` (n, 3) onto +z."""
    axis = np.cross(up_seen, np.array([0.0, 0.0, 1.0]))
    sin = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(sin, up_seen[:, 2])
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(sin[:, None] > 1e-12, axis / sin[:, None], 0.0)
    return unit * angle[:, None]


def rest_levelled_lin_acc(quat0_wxyz, gyr_rps, acc_mps2, dt_s, rest) -> tuple[np.ndarray, np.ndarray]:
    """(gravity-free acceleration ENU (n, 3) m/s², tilt correction φ (n, 3) rad) from the sensor's
    gyro (n, 3) rad/s and specific force (n, 3) m/s², the step ending at each sample dt_s (n,) s,
    the detected rest (n,) bool and the attitude sensor→ENU at the first sample (w, x, y, z).
    Without any rest, φ is zero (the gyro alone)."""
    gyr = np.nan_to_num(np.asarray(gyr_rps, float))
    acc = np.nan_to_num(np.asarray(acc_mps2, float))
    rest = np.asarray(rest, bool)
    n = len(gyr)
    bias = np.zeros(3)
    rotvecs = gyr.copy()
    edges = np.flatnonzero(np.diff(np.r_[0, rest.astype(int), 0]))
    for a, b in zip(edges[0::2], edges[1::2]):  # the bias of each rest holds until the next one
        bias = gyr[a:b].mean(axis=0)
        rotvecs[a:] = (gyr[a:] - bias)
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
