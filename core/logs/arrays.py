"""Checks shared by the array-file imports (.mat, .hdf5, .npz): shapes, orientation, rate.

MATLAB v7.3 (HDF5) stores matrices transposed, so an ``N×3`` array may arrive as ``3×N``:
orientation is decided by shape (the axis of length ``width`` is the channel axis).
"""

from __future__ import annotations

import numpy as np

from imuscope.core.errors import LogFormatError

MAX_SAMPLES = 200_000_000  # ~1 week at 285 Hz: larger claims are corrupt headers, not data


def as_columns(path, key: str, value, width: int, n: int | None = None) -> np.ndarray:
    """``value`` as a float (N, width) array (accepting (width, N)); LogFormatError if it is not one."""
    array = np.asarray(value)
    if array.dtype.kind not in "biuf":
        raise LogFormatError(path, f"{key!r} holds {array.dtype} data, expected numbers")
    if array.ndim == 1 and width == 1:
        array = array.reshape(-1, 1)
    if array.ndim != 2:
        raise LogFormatError(path, f"{key!r} has shape {array.shape}, expected N×{width}")
    if array.shape[1] != width and array.shape[0] == width:
        array = array.T
    if array.shape[1] != width:
        raise LogFormatError(path, f"{key!r} has shape {array.shape}, expected N×{width}")
    if n is not None and array.shape[0] != n:
        raise LogFormatError(path, f"{key!r} has {array.shape[0]} samples, the gyroscope has {n}")
    array = array.astype(float)
    array[~np.isfinite(array)] = np.nan  # ±inf is no reading: missing, like NaN
    return array


def as_rate_hz(path, key: str, value) -> float:
    """A positive, finite sampling rate in Hz from a scalar (any shape holding one number)."""
    array = np.asarray(value)
    if array.dtype.kind not in "biuf" or array.size != 1:
        raise LogFormatError(
            path, f"{key!r} must be one number (Hz), got {array.dtype} of shape {array.shape}"
        )
    rate = float(array.reshape(-1)[0])
    if not np.isfinite(rate) or rate < 1e-3 or rate > 1e6:
        raise LogFormatError(path, f"{key!r} = {rate!r} is not a plausible sampling rate in Hz")
    return rate


def check_size(path, key: str, shape, itemsize: int, available_bytes: int | None = None) -> None:
    """Refuse arrays whose declared size is absurd or larger than the bytes that hold them."""
    count = int(np.prod(shape, dtype=np.float64)) if len(shape) else 1
    if count > MAX_SAMPLES * 4:
        raise LogFormatError(
            path, f"{key!r} claims {count} values (shape {tuple(shape)}): corrupt header"
        )
    if available_bytes is not None and count * itemsize > available_bytes:
        raise LogFormatError(
            path, f"{key!r} claims {count * itemsize} bytes but only {available_bytes} are stored"
        )
