"""The report's 4×4 transformation matrices, exactly as printed, and how they map onto ours.

Convention of the report (seed-method.md, "4×4 transformation matrices"): homogeneous **row**
vectors multiplied on the left, ``V' = V · M``, with ``V = [dx, dy, dz, 0]`` for a direction.

How the printed labels map onto standard rotations (column vectors, right-handed, active):
with column vectors a printed matrix P acts as ``P @ v``; with the report's row vectors it acts as
``v @ P`` = ``P.T @ v`` — the inverse rotation.

===================  =====================================  ==================================
printed label        P (as a column-vector matrix)           V · P (the report's use)
===================  =====================================  ==================================
"Rx" by angle a      rotation about **Y** by +a              rotation about Y by −a
"Ry" by angle b      rotation about **X** by +b              rotation about X by −b
"Rz" by angle c      rotation about Z by +c                  rotation about Z by −c
"T"  by D            translation in the last column          (wrong for row vectors: see below)
===================  =====================================  ==================================

So ``V · P_Rx(a) · P_Ry(b) · P_Rz(c)`` equals ``(R @ v)`` with ``R = (P_Rx P_Ry P_Rz)ᵀ`` — checked
against scipy in ``tests/core/fusion/test_fusion_seed.py``. The printed translation puts D in the last column,
which only works for column vectors; with the report's row vectors the translation must sit in
the bottom row (:func:`translation_row_vector`), also tested.

imuscope uses these matrices for one job, the report's gravity removal: the row-vector form of the
relative rotation ``R_Δ = R_0ᵀ R_now`` (sensor_now → sensor_0) rotates the negated initial gravity
into the current sensor frame, ``Ap'' = Ap' · M(R_Δ)``. With our roll/pitch/yaw (ZYX, ENU)
``R_Δ = Rz(yaw) Ry(pitch) Rx(roll)``, so in the report's matrices
``M(R_Δ) = P_Rz(yaw) · P_Rx(pitch) · P_Ry(roll)`` (labels as printed).
"""

from __future__ import annotations

import numpy as np


def _stack(entries, angle):
    angle = np.asarray(angle, dtype=float)
    out = np.zeros(angle.shape + (4, 4))
    for (row, col), value in entries.items():
        out[..., row, col] = value
    out[..., 3, 3] = 1.0
    return out


def printed_rx(angle_rad) -> np.ndarray:
    """The report's matrix labelled "about X by Rx", as printed (turns about Y)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return _stack({(0, 0): c, (0, 2): s, (1, 1): 1.0, (2, 0): -s, (2, 2): c}, angle_rad)


def printed_ry(angle_rad) -> np.ndarray:
    """The report's matrix labelled "about Y by Ry", as printed (turns about X)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return _stack({(0, 0): 1.0, (1, 1): c, (1, 2): -s, (2, 1): s, (2, 2): c}, angle_rad)


def printed_rz(angle_rad) -> np.ndarray:
    """The report's matrix labelled "about Z by Rz", as printed."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return _stack({(0, 0): c, (0, 1): -s, (1, 0): s, (1, 1): c, (2, 2): 1.0}, angle_rad)


def printed_translation(d) -> np.ndarray:
    """The report's translation as printed: D in the last column (right only for column vectors)."""
    m = np.eye(4)
    m[:3, 3] = d
    return m


def translation_row_vector(d) -> np.ndarray:
    """Translation for the report's row vectors ``[x, y, z, 1] · T``: D in the bottom row (the fix)."""
    m = np.eye(4)
    m[3, :3] = d
    return m


def row_vector_matrix(rotation: np.ndarray) -> np.ndarray:
    """4×4 row-vector form of a column-vector rotation R (…, 3, 3): ``[v, 0] · M = [R v, 0]``."""
    rotation = np.asarray(rotation, dtype=float)
    out = np.zeros(rotation.shape[:-2] + (4, 4))
    out[..., :3, :3] = np.swapaxes(rotation, -1, -2)
    out[..., 3, 3] = 1.0
    return out


def relative_rotation_row_matrix(roll_rad, pitch_rad, yaw_rad) -> np.ndarray:
    """``M(R_Δ)`` from the ZYX angles of R_Δ, built only from the printed matrices.

    ``[v, 0] · M`` = ``[R_Δᵀ v, 0]``, R_Δ = Rz(yaw) Ry(pitch) Rx(roll).
    """
    return printed_rz(yaw_rad) @ printed_rx(pitch_rad) @ printed_ry(roll_rad)


def gravity_at_current_attitude(initial_acc, roll_rad, pitch_rad, yaw_rad) -> np.ndarray:
    """The report's steps 1–2: ``Ap'' = [−A0, 0] · M(R_Δ)`` → (…, 3), expected −gravity now."""
    ap = np.append(-np.asarray(initial_acc, dtype=float), 0.0)
    return (ap @ relative_rotation_row_matrix(roll_rad, pitch_rad, yaw_rad))[..., :3]
