"""Frames and rotations: the one place where imuscope converts between sensor, ENU and OpenGL.

Conventions (see ../shared/spec/interfaces.md):
- World frame ENU: x East, y North, z Up, right-handed.
- Quaternions are w-first ``[w, x, y, z]``, unit length, rotating sensor-frame vectors into the
  world frame: ``v_world = q ⊗ v_sensor ⊗ q*``.
- OpenGL's native frame (x right, y up, z towards the viewer): world (E, N, U) → GL (E, U, −N).

All functions are vectorised over leading dimensions: a quaternion array is (..., 4), vectors
(..., 3).
"""

from __future__ import annotations

import numpy as np

IDENTITY_QUAT = np.array([1.0, 0.0, 0.0, 0.0])

ENU_TO_GL = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""Matrix taking a world ENU vector to OpenGL coordinates: (E, N, U) → (E, U, −N)."""


def enu_to_gl(vectors_enu: np.ndarray) -> np.ndarray:
    """World ENU points or vectors (..., 3) → OpenGL coordinates (..., 3)."""
    return np.asarray(vectors_enu, dtype=float) @ ENU_TO_GL.T


def gl_to_enu(vectors_gl: np.ndarray) -> np.ndarray:
    """OpenGL coordinates (..., 3) → world ENU (..., 3); inverse of :func:`enu_to_gl`."""
    return np.asarray(vectors_gl, dtype=float) @ ENU_TO_GL


def quat_normalize(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product p ⊗ q (w-first), broadcasting over leading dimensions."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by quaternions q (..., 4): sensor → world for imuscope's quats."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate world vectors into the sensor frame: q* ⊗ v ⊗ q."""
    return quat_rotate(quat_conjugate(q), v)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) with ``R @ v_sensor = v_world``."""
    q = quat_normalize(q)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def quat_from_matrix(matrix: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4), w ≥ 0, from rotation matrices (..., 3, 3)."""
    m = np.asarray(matrix, dtype=float)
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    # Four candidate formulas; each is stable where its pivot is largest.
    candidates = np.stack(
        [
            np.stack(
                [
                    1 + trace,
                    m[..., 2, 1] - m[..., 1, 2],
                    m[..., 0, 2] - m[..., 2, 0],
                    m[..., 1, 0] - m[..., 0, 1],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 2, 1] - m[..., 1, 2],
                    1 + 2 * m[..., 0, 0] - trace,
                    m[..., 0, 1] + m[..., 1, 0],
                    m[..., 0, 2] + m[..., 2, 0],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 0, 2] - m[..., 2, 0],
                    m[..., 0, 1] + m[..., 1, 0],
                    1 + 2 * m[..., 1, 1] - trace,
                    m[..., 1, 2] + m[..., 2, 1],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 1, 0] - m[..., 0, 1],
                    m[..., 0, 2] + m[..., 2, 0],
                    m[..., 1, 2] + m[..., 2, 1],
                    1 + 2 * m[..., 2, 2] - trace,
                ],
                -1,
            ),
        ],
        axis=-2,
    )
    pivots = np.stack([trace, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    best = np.argmax(pivots, axis=-1)
    q = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]
    q = quat_normalize(q)
    return np.where(q[..., :1] < 0, -q, q)


def quat_from_axis_angle(axis: np.ndarray, angle_rad) -> np.ndarray:
    """Quaternions (..., 4) turning by angle_rad about the unit axis (..., 3)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * np.asarray(angle_rad, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def quat_from_rotvec(rotvec: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) from rotation vectors (..., 3), radians; safe at zero."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(x/2)/x → 1/2 as x → 0 (Taylor), avoiding 0/0.
    small = angle < 1e-8
    scale = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate([np.cos(half), scale * rotvec], axis=-1)


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3), radians, of the shortest rotation each quaternion represents."""
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0, -q, q)
    sin_half = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin_half, q[..., :1])
    scale = np.where(sin_half < 1e-12, 2.0, angle / np.where(sin_half < 1e-12, 1.0, sin_half))
    return scale * q[..., 1:]


def quat_angle_deg(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Angle in degrees of the rotation between p and q (..., 4)."""
    # atan2 of the error quaternion's parts stays accurate for tiny angles (arccos does not)
    error = quat_multiply(quat_conjugate(quat_normalize(p)), quat_normalize(q))
    return np.rad2deg(
        2.0 * np.arctan2(np.linalg.norm(error[..., 1:], axis=-1), np.abs(error[..., 0]))
    )


def quat_to_euler_deg(q: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) in degrees, ZYX aerospace order, of sensor→ENU quaternions (..., 4).

    Yaw is measured counter-clockwise from East (ENU), so heading clockwise from North is
    ``90° − yaw``.
    """
    w, x, y, z = np.moveaxis(quat_normalize(q), -1, 0)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.rad2deg(np.stack([roll, pitch, yaw], axis=-1))


def compass_yaw_deg(
    q: np.ndarray, mag_sensor: np.ndarray, yaw_deg: np.ndarray | None = None
) -> np.ndarray:
    """The yaw (°, counter-clockwise from East, as :func:`quat_to_euler_deg`) that the compass
    alone gives with the tilt of the attitudes ``q`` (..., 4): the estimate's yaw less the angle
    by which it turns the measured field ``mag_sensor`` (..., 3, any unit) away from north, in
    (−180°, 180°]. Equal to the estimate's yaw when the estimate agrees with the compass; where a
    disturbance pulls the field the two part. NaN where the field is missing. ``yaw_deg``: the
    estimate's yaw when the caller has it already (the plots do)."""
    field = quat_rotate(q, mag_sensor)  # the field in ENU as the estimate sees it
    off_north = np.arctan2(-field[..., 0], field[..., 1])  # counter-clockwise from north
    yaw = np.deg2rad(quat_to_euler_deg(q)[..., 2] if yaw_deg is None else yaw_deg) - off_north
    return np.rad2deg(np.angle(np.exp(1j * yaw)))


def quat_from_euler_deg(roll_pitch_yaw_deg: np.ndarray) -> np.ndarray:
    """Inverse of :func:`quat_to_euler_deg` (ZYX: yaw about z, then pitch about y, then roll)."""
    r, p, y = np.moveaxis(np.deg2rad(np.asarray(roll_pitch_yaw_deg, dtype=float)), -1, 0)
    qz = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), y)
    qy = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), p)
    qx = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), r)
    return quat_multiply(quat_multiply(qz, qy), qx)


def quat_scipy_xyzw(q: np.ndarray) -> np.ndarray:
    """w-first → scipy's scalar-last order, for oracles and peers that want it."""
    return np.roll(np.asarray(q, dtype=float), -1, axis=-1)


def quat_from_scipy_xyzw(q_xyzw: np.ndarray) -> np.ndarray:
    """scipy's scalar-last order → imuscope's w-first."""
    return np.roll(np.asarray(q_xyzw, dtype=float), 1, axis=-1)


def quat_slerp(p: np.ndarray, q: np.ndarray, fraction) -> np.ndarray:
    """Spherical interpolation from p to q by fraction in [0, 1] (broadcasting)."""
    p = quat_normalize(p)
    q = quat_normalize(q)
    dot = np.sum(p * q, axis=-1, keepdims=True)
    q = np.where(dot < 0, -q, q)
    dot = np.abs(dot)
    fraction = np.asarray(fraction, dtype=float)[..., None] if np.ndim(fraction) else fraction
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    linear = sin_theta < 1e-6
    safe = np.where(linear, 1.0, sin_theta)
    a = np.where(linear, 1.0 - fraction, np.sin((1.0 - fraction) * theta) / safe)
    b = np.where(linear, fraction, np.sin(fraction * theta) / safe)
    return quat_normalize(a * p + b * q)
