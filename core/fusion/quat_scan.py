"""Vectorised cumulative quaternion product: the gyro strapdown integration of a whole block.

``cumulative_product(q0, deltas)[i] = q0 ⊗ deltas[0] ⊗ … ⊗ deltas[i]``, computed by a two-level
blocked scan (a sequential loop over 64 positions, vectorised over all chunks, then the chunk
totals recursively), so the Python loop count is O(64 · log₆₄ n) instead of n.
"""

from __future__ import annotations

import numpy as np

CHUNK = 64


def _qmul(p, q):
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(np.broadcast_shapes(p.shape, q.shape))
    out[..., 0] = pw * qw - px * qx - py * qy - pz * qz
    out[..., 1] = pw * qx + px * qw + py * qz - pz * qy
    out[..., 2] = pw * qy - px * qz + py * qw + pz * qx
    out[..., 3] = pw * qz + px * qy - py * qx + pz * qw
    return out


def cumulative_product(q0: np.ndarray, deltas: np.ndarray) -> np.ndarray:
    """(n, 4) running products q0 ⊗ δ0 ⊗ … ⊗ δi (w-first), renormalised."""
    deltas = np.asarray(deltas, dtype=float)
    n = deltas.shape[0]
    q0 = np.asarray(q0, dtype=float)
    if n == 0:
        return np.zeros((0, 4))
    if n <= CHUNK:
        out = np.empty((n, 4))
        current = q0
        for i in range(n):
            current = _qmul(current, deltas[i])
            out[i] = current
        return out / np.linalg.norm(out, axis=1, keepdims=True)
    chunks = -(-n // CHUNK)
    padded = np.zeros((chunks * CHUNK, 4))
    padded[:, 0] = 1.0
    padded[:n] = deltas
    local = padded.reshape(chunks, CHUNK, 4).copy()
    for k in range(1, CHUNK):
        local[:, k] = _qmul(local[:, k - 1], local[:, k])
    totals = local[:, -1]
    prefix = cumulative_product(q0, totals)
    starts = np.concatenate([q0[None, :], prefix[:-1]])
    out = _qmul(starts[:, None, :], local).reshape(-1, 4)[:n]
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def rotvec_to_quat(rotvec: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions of small body rotations (n, 3), radians; exact, safe at zero."""
    angle = np.sqrt(np.einsum("ij,ij->i", rotvec, rotvec))
    half = 0.5 * angle
    small = angle < 1e-8
    scale = np.where(small, 0.5 - angle * angle / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    out = np.empty((rotvec.shape[0], 4))
    out[:, 0] = np.cos(half)
    out[:, 1:] = rotvec * scale[:, None]
    return out
