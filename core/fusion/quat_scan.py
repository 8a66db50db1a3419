"""Fast quaternion kernels for the vectorised engines, in component-major layout.

Arrays here are (4, n) — w, x, y, z rows, each contiguous — because numpy is several times faster
on contiguous rows than on the columns of an (n, 4) array. ``cumulative_product`` is the gyro
strapdown integration of a whole block: ``out[:, i] = q0 ⊗ δ_0 ⊗ … ⊗ δ_i``, computed by a blocked
scan (a loop over the 64 positions of a chunk, vectorised over all chunks, then the chunk totals
recursively), so the Python loop count is O(64 · log₆₄ n) instead of n.
"""

from __future__ import annotations

import numpy as np

CHUNK = 64


def qmul4(p, q):
    """Hamilton product of (4, …) arrays (w-first rows), broadcasting."""
    pw, px, py, pz = p[0], p[1], p[2], p[3]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ]
    )


def normalize4(q):
    return q / np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


ROTATE_CHUNK = 8192  # samples per pass of rotate4: its four scratch rows (256 kB) stay in cache


def rotate4(q, v):
    """Rotate (3, n) vectors by (4, n) quaternions (sensor → world): v + w·t + u×t, t = 2·u×v.

    Rows may be strided views (``quat.T`` of an (n, 4) array): the work goes through cache-sized
    chunks with in-place products, so nothing is copied and no full-length temporary is made,
    ~2.5× faster than the plain expression with its dozen n-long temporaries and the copies."""
    n = q.shape[1]
    out = np.empty((3, n))
    work = np.empty((4, min(n, ROTATE_CHUNK)))
    for start in range(0, n, ROTATE_CHUNK):
        stop = min(n, start + ROTATE_CHUNK)
        w, x, y, z = q[:, start:stop]
        vx, vy, vz = v[:, start:stop]
        tx, ty, tz, tmp = work[:, : stop - start]
        np.multiply(y, vz, out=tx)
        tx -= np.multiply(z, vy, out=tmp)
        tx += tx
        np.multiply(z, vx, out=ty)
        ty -= np.multiply(x, vz, out=tmp)
        ty += ty
        np.multiply(x, vy, out=tz)
        tz -= np.multiply(y, vx, out=tmp)
        tz += tz
        ox, oy, oz = out[:, start:stop]
        np.multiply(w, tx, out=ox)
        ox += vx
        ox += np.multiply(y, tz, out=tmp)
        ox -= np.multiply(z, ty, out=tmp)
        np.multiply(w, ty, out=oy)
        oy += vy
        oy += np.multiply(z, tx, out=tmp)
        oy -= np.multiply(x, tz, out=tmp)
        np.multiply(w, tz, out=oz)
        oz += vz
        oz += np.multiply(x, ty, out=tmp)
        oz -= np.multiply(y, tx, out=tmp)
    return out


def rotvec_to_quat4(rotvec):
    """(4, n) quaternions of body rotations given as (3, n) rotation vectors, radians; safe at 0."""
    angle2 = rotvec[0] * rotvec[0] + rotvec[1] * rotvec[1] + rotvec[2] * rotvec[2]
    angle = np.sqrt(angle2)
    half = 0.5 * angle
    small = angle < 1e-6
    # sin(a/2)/a → 1/2 − a²/48 for small a (Taylor; exact to double precision below 1e-6)
    scale = np.where(small, 0.5 - angle2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate([np.cos(half)[None, :], rotvec * scale])


def cumulative_product(q0: np.ndarray, deltas: np.ndarray, normalize: bool = True) -> np.ndarray:
    """(4, n) running products q0 ⊗ δ0 ⊗ … ⊗ δi of (4, n) deltas; q0 (4,). ``normalize=False``
    skips the final renormalisation (rounding drift is ~1e-16 per product) when the caller does it."""
    n = deltas.shape[1]
    q0 = np.asarray(q0, dtype=float).reshape(4)
    if n == 0:
        return np.zeros((4, 0))
    if n <= CHUNK:
        out = np.empty((4, n))
        current = q0
        for i in range(n):
            current = qmul4(current, deltas[:, i])
            out[:, i] = current
        return normalize4(out) if normalize else out
    chunks = -(-n // CHUNK)
    padded = np.zeros((4, chunks * CHUNK))
    padded[0] = 1.0
    padded[:, :n] = deltas
    # (4, CHUNK, chunks): position-in-chunk major, so each step reads contiguous rows
    local = np.ascontiguousarray(padded.reshape(4, chunks, CHUNK).transpose(0, 2, 1))
    for k in range(1, CHUNK):
        local[:, k, :] = qmul4(local[:, k - 1, :], local[:, k, :])
    prefix = cumulative_product(q0, local[:, -1, :], normalize)
    starts = np.concatenate([q0[:, None], prefix[:, :-1]], axis=1)
    out = qmul4(starts[:, None, :], local)  # (4, CHUNK, chunks)
    out = out.transpose(0, 2, 1).reshape(4, -1)[:, :n]
    return normalize4(out) if normalize else out
