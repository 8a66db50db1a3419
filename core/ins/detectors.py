"""Zero-velocity detectors of the foot-mounted navigation literature, as test statistics.

Each detector turns a window of ``window_samples`` readings into one number per sample; the
foot (or the board) is taken to stand still where the statistic is *below* a threshold. The
windows are centred on the sample (offline: the whole log is at hand), so a stance is found
from its first quiet sample, not ``window_samples`` later.

- **SHOE** (Skog, Händel, Nilsson, Rantakokko, "Zero-velocity detection — an algorithm
  evaluation", IEEE TBME 2010): the generalised likelihood ratio test of "still" against
  "moving"; with the specific force ``a`` (m/s²), its window mean ``ā``, the angular rate ``ω``
  (rad/s), gravity ``g`` and the white-noise standard deviations ``σ_a``, ``σ_ω``:
  ``T = 1/W Σ (‖a − g·ā/‖ā‖‖² / σ_a² + ‖ω‖² / σ_ω²)``. Dimensionless; its threshold is in
  the same normalisation as PyShoe's (σ_a = 0.01 m/s², σ_ω = 0.1 °/s by default), so
  thresholds of 10⁶…10⁹ are usual for a walking foot.
- **ARED** (angular rate energy detector, same paper): ``T = 1/W Σ ‖ω‖²``; here its square
  root, the RMS angular rate in °/s.
- **AMVD** (acceleration moving variance detector, same paper): ``T = 1/W Σ ‖a − ā‖²``; here
  its square root, the RMS deviation of the specific force from its window mean in g.
- **MBGTD** (memory-based graph-theoretic detector, the PyShoe study's fourth detector; our
  reading of it): the window's readings are the nodes of a graph, joined when their specific
  forces lie within a distance of each other; the window is still when the graph is complete,
  i.e. when the largest pairwise distance (the diameter of the window's cloud of specific-force
  vectors) is below the threshold, in g.

All four are vectorised over the whole log (sliding sums and maxima, no loop over samples).
"""

from __future__ import annotations

import numpy as np

from imuscope.core.samples import GRAVITY_MPS2

DETECTOR_KINDS = ("shoe", "ared", "amvd", "mbgtd")


def _centred_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean over the ``window`` samples centred on each sample (N, …); the window is clipped
    at the ends of the log (fewer samples there)."""
    n = len(values)
    half_left = (window - 1) // 2
    half_right = window - 1 - half_left
    padded = np.concatenate([np.zeros((1, *values.shape[1:])), np.cumsum(values, axis=0)])
    idx = np.arange(n)
    lo = np.clip(idx - half_left, 0, n)
    hi = np.clip(idx + half_right + 1, 0, n)
    count = (hi - lo).reshape(-1, *([1] * (values.ndim - 1)))
    return (padded[hi] - padded[lo]) / count


def _clean(values: np.ndarray) -> np.ndarray:
    return np.nan_to_num(np.asarray(values, dtype=float))


def shoe_statistic(
    acc_mps2,
    gyro_radps,
    window: int,
    acc_noise_mps2: float = 0.01,
    gyro_noise_radps: float = 0.1 * np.pi / 180,
) -> np.ndarray:
    """SHOE's GLRT statistic (N,), dimensionless (see the module docstring)."""
    acc, gyro = _clean(acc_mps2), _clean(gyro_radps)
    mean_acc = _centred_mean(acc, window)
    direction = mean_acc / np.maximum(np.linalg.norm(mean_acc, axis=1, keepdims=True), 1e-9)
    # Σ over the window of ‖a_k − g·u‖², u the window's mean direction: expanded so that one
    # sliding mean of a, of ‖a‖² and of ‖ω‖² is all it takes (u is constant inside a window)
    mean_acc2 = _centred_mean(np.einsum("ij,ij->i", acc, acc), window)
    acc_term = (
        mean_acc2
        - 2.0 * GRAVITY_MPS2 * np.einsum("ij,ij->i", mean_acc, direction)
        + GRAVITY_MPS2**2
    )
    gyro_term = _centred_mean(np.einsum("ij,ij->i", gyro, gyro), window)
    return np.maximum(acc_term, 0.0) / acc_noise_mps2**2 + gyro_term / gyro_noise_radps**2


def ared_statistic(gyro_radps, window: int) -> np.ndarray:
    """ARED: RMS angular rate over the window (N,), °/s."""
    gyro = _clean(gyro_radps)
    return np.degrees(np.sqrt(_centred_mean(np.einsum("ij,ij->i", gyro, gyro), window)))


def amvd_statistic(acc_mps2, window: int) -> np.ndarray:
    """AMVD: RMS deviation of the specific force from its window mean (N,), g."""
    acc = _clean(acc_mps2)
    mean = _centred_mean(acc, window)
    mean2 = _centred_mean(np.einsum("ij,ij->i", acc, acc), window)
    variance = np.maximum(mean2 - np.einsum("ij,ij->i", mean, mean), 0.0)
    return np.sqrt(variance) / GRAVITY_MPS2


def mbgtd_statistic(acc_mps2, window: int) -> np.ndarray:
    """MBGTD: the largest distance between two specific forces of the window (N,), g."""
    acc = _clean(acc_mps2)
    n = len(acc)
    if n == 0:
        return np.zeros(0)
    half_left = (window - 1) // 2
    # the pair (k, k + lag) lies in the window centred on s when s − half_left ≤ k and
    # k + lag ≤ s − half_left + window − 1: a sliding max of each lag's distances does it
    diameter = np.zeros(n)
    for lag in range(1, window):
        dist = np.full(n, 0.0)
        dist[: n - lag] = np.linalg.norm(acc[lag:] - acc[:-lag], axis=1) if n > lag else 0.0
        span = (
            window - lag
        )  # starts k of such pairs in one window: s − half_left … s − half_left + span − 1
        best = np.full(n, 0.0)
        for offset in range(span):
            start = -half_left + offset
            shifted = np.zeros(n)
            if start >= 0:
                shifted[: n - start] = dist[start:] if start < n else 0.0
            else:
                shifted[-start:] = dist[: n + start]
            np.maximum(best, shifted, out=best)
        np.maximum(diameter, best, out=diameter)
    return diameter / GRAVITY_MPS2


def statistic(
    kind: str,
    acc_mps2,
    gyro_radps,
    window: int,
    acc_noise_mps2: float = 0.01,
    gyro_noise_radps: float = 0.1 * np.pi / 180,
) -> np.ndarray:
    """The statistic of detector ``kind`` (one of DETECTOR_KINDS) for the whole log (N,)."""
    window = max(1, int(window))
    if kind == "shoe":
        return shoe_statistic(acc_mps2, gyro_radps, window, acc_noise_mps2, gyro_noise_radps)
    if kind == "ared":
        return ared_statistic(gyro_radps, window)
    if kind == "amvd":
        return amvd_statistic(acc_mps2, window)
    if kind == "mbgtd":
        return mbgtd_statistic(acc_mps2, window)
    raise ValueError(
        f"unknown zero-velocity detector {kind!r}; expected one of {', '.join(DETECTOR_KINDS)}"
    )
