"""Import of the BROAD benchmark trials (Laidig et al. 2021), as ``.mat`` (v5) or ``.hdf5``.

Keys: ``imu_gyr`` (N×3 rad/s), ``imu_acc`` (N×3 m/s², specific force), ``imu_mag`` (N×3 µT,
optional), ``opt_quat`` (N×4 w-first sensor→ENU), ``opt_pos`` (N×3 m, ENU), ``movement`` (N×1,
1 = motion phase), ``sampling_rate`` (Hz). There is no time column: ``t = i / rate``.
Readings are converted to g, °/s and gauss; the reference goes into ``true_quat``,
``true_pos_m`` and ``moving``, NaN kept where the markers were hidden. In HDF5 files (MATLAB v7.3
or h5py) the arrays may be stored transposed; orientation is told by shape.

The whole trial is loaded (these files are a few MB; neither format streams rows).
"""

from __future__ import annotations

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.arrays import as_columns, as_rate_hz, check_size
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.samples import SampleBlock

REQUIRED_KEYS = ("imu_gyr", "imu_acc", "sampling_rate")
OPTIONAL_KEYS = ("imu_mag", "opt_quat", "opt_pos", "movement")


def _text(value) -> str:
    array = np.asarray(value)
    if array.dtype.kind in "US":
        return " ".join(str(v) for v in array.reshape(-1))[:4000]
    return ""


def build_broad(path, arrays: dict, format_name: str, header_extra: dict) -> ArrayLogReader:
    """The reader for BROAD-keyed arrays (after the container was opened)."""
    missing = [key for key in REQUIRED_KEYS if key not in arrays]
    if missing:
        listing = header_extra.get("variables")
        if listing is None:
            listing = [
                (k, tuple(np.shape(v)), str(np.asarray(v).dtype))
                for k, v in arrays.items()
                if not k.startswith("__")
            ]
        found = ", ".join(
            f"{name} {'×'.join(map(str, shape)) or 'scalar'} {kind}"
            for name, shape, kind in listing[:20]
        )
        more = f" and {len(listing) - 20} more" if len(listing) > 20 else ""
        raise LogFormatError(
            path,
            f"not a BROAD trial: missing {', '.join(missing)} (found: {found or 'nothing'}{more}); "
            f"a recording in another layout can be read with --map (docs/formats.md)",
        )
    rate_hz = as_rate_hz(path, "sampling_rate", arrays["sampling_rate"])
    gyro = as_columns(path, "imu_gyr", arrays["imu_gyr"], 3)
    n = gyro.shape[0]
    acc = as_columns(path, "imu_acc", arrays["imu_acc"], 3, n)
    mag = as_columns(path, "imu_mag", arrays["imu_mag"], 3, n) if "imu_mag" in arrays else None
    truth = {}
    if "opt_quat" in arrays:
        truth["true_quat"] = as_columns(path, "opt_quat", arrays["opt_quat"], 4, n)
    if "opt_pos" in arrays:
        truth["true_pos_m"] = as_columns(path, "opt_pos", arrays["opt_pos"], 3, n)
    if "movement" in arrays:
        movement = as_columns(path, "movement", arrays["movement"], 1, n)[:, 0]
        truth["moving"] = np.nan_to_num(movement, nan=0.0) > 0.5
    if "true_quat" in truth and "true_pos_m" not in truth:
        truth["true_pos_m"] = np.full((n, 3), np.nan)
    if "true_quat" in truth and "moving" not in truth:
        truth["moving"] = np.ones(n, dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):  # absurd values become inf → invalid
        block = SampleBlock.from_si(
            np.arange(n) / rate_hz, acc_mps2=acc, gyro_radps=gyro, mag_microtesla=mag, **truth
        )
    header = {
        "source_format": format_name,
        "device": "BROAD trial (myon aktos-t)",
        "sampling_rate_hz": rate_hz,
        "sample_interval_ms": 1000.0 / rate_hz,
        "data_interval_ms": 1000.0 / rate_hz,
        "has_truth": "true_quat" in truth,
    }
    header.update(header_extra)
    if "info" in arrays and _text(arrays["info"]):
        header["info"] = _text(arrays["info"])
    return ArrayLogReader(path, block, header, format_name)


def read_broad_mat(path) -> ArrayLogReader:
    """A BROAD ``.mat`` (MATLAB v5) trial. Raises LogFormatError for anything else.

    Read with :mod:`imuscope.core.logs.mat5`, not scipy.io.loadmat, which can crash on corrupt files.
    """
    from imuscope.core.logs.mat5 import read_mat5

    try:
        arrays = read_mat5(path, wanted=set(REQUIRED_KEYS + OPTIONAL_KEYS + ("info",)))
    except MemoryError as exc:
        raise LogFormatError(
            path, "MATLAB file declares more data than fits in memory (corrupt?)"
        ) from exc
    if any(key not in arrays for key in REQUIRED_KEYS):
        from imuscope.core.logs.mat5 import list_mat5

        return build_broad(path, arrays, "broad-mat", {"variables": list_mat5(path)})
    return build_broad(path, arrays, "broad-mat", {})


def _hdf5_listing(handle) -> list[tuple[str, tuple, str]]:
    """(name, shape, dtype) of the datasets in an open HDF5 file (MATLAB v7.3 stores them
    transposed: the shape is shown as MATLAB would, reversed)."""
    import h5py

    found = []

    def visit(name, item):
        if isinstance(item, h5py.Dataset) and not name.startswith("#") and len(found) < 200:
            found.append((name, tuple(reversed(item.shape)), str(item.dtype)))

    handle.visititems(visit)
    return found


def read_broad_hdf5(path) -> ArrayLogReader:
    """A BROAD trial in HDF5 (MATLAB v7.3 or written with h5py); arrays in either orientation."""
    import h5py

    arrays = {}
    try:
        with h5py.File(path, "r") as handle:
            for key in REQUIRED_KEYS + OPTIONAL_KEYS:
                if key not in handle:
                    continue
                item = handle[key]
                if not isinstance(item, h5py.Dataset):
                    raise LogFormatError(
                        path, f"{key!r} is a {type(item).__name__}, expected an array"
                    )
                if item.dtype.kind not in "biuf":
                    raise LogFormatError(path, f"{key!r} holds {item.dtype} data, expected numbers")
                check_size(path, key, item.shape, item.dtype.itemsize)
                arrays[key] = item[()]
            listing = None if all(k in arrays for k in REQUIRED_KEYS) else _hdf5_listing(handle)
    except LogFormatError:
        raise
    except MemoryError as exc:
        raise LogFormatError(
            path, "HDF5 file declares more data than fits in memory (corrupt?)"
        ) from exc
    except Exception as exc:  # noqa: BLE001 — h5py raises OSError, KeyError, ValueError… on bad bytes
        raise LogFormatError(
            path, f"unreadable HDF5 file ({type(exc).__name__}: {exc})"[:300]
        ) from exc
    return build_broad(
        path, arrays, "broad-hdf5", {} if listing is None else {"variables": listing}
    )
