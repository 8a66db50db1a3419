"""Import of the VQF test recording format: a numpy ``.npz`` with ``gyr`` (N×3 rad/s),
``acc`` (N×3 m/s²), optional ``mag`` (N×3 µT) and ``sampling_rate`` (Hz); t = i / rate.

Security: the file is opened with ``numpy.load(path, allow_pickle=False)`` only, and before
that every member's ``.npy`` header is checked: object arrays (which would need pickle) are
refused with a LogFormatError, as are members that claim more data than they store.
"""

from __future__ import annotations

import zipfile

import numpy as np

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.arrays import as_columns, as_rate_hz, check_size
from imuscope.core.logs.base import ArrayLogReader
from imuscope.core.samples import SampleBlock

KEYS = ("gyr", "acc", "mag", "sampling_rate")


def _check_members(path) -> None:
    """Refuse pickles and impossible sizes by reading only the .npy headers inside the zip."""
    from numpy.lib import format as npy_format

    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            if not info.filename.endswith(".npy"):
                continue
            key = info.filename[:-4]
            with archive.open(info) as member:
                version = npy_format.read_magic(member)
                if version == (1, 0):
                    shape, _, dtype = npy_format.read_array_header_1_0(member)
                else:
                    shape, _, dtype = npy_format.read_array_header_2_0(member)
            if dtype.hasobject:
                raise LogFormatError(
                    path,
                    f"member {key!r} holds Python objects (pickle); refused — "
                    f"imuscope never runs code from data files",
                )
            check_size(path, key, shape, dtype.itemsize, info.file_size)


def read_vqf_npz(path) -> ArrayLogReader:
    """The VQF ``.npz`` recording at ``path``. Raises LogFormatError for anything else."""
    arrays = {}
    try:
        _check_members(path)
        with np.load(path, allow_pickle=False) as archive:
            names = list(archive.files)
            for key in KEYS:
                if key in names:
                    arrays[key] = archive[key]
    except LogFormatError:
        raise
    except MemoryError as exc:
        raise LogFormatError(path, "npz member larger than memory (corrupt?)") from exc
    except Exception as exc:  # noqa: BLE001 — zipfile/numpy raise many types on bad bytes
        raise LogFormatError(
            path, f"unreadable .npz file ({type(exc).__name__}: {exc})"[:300]
        ) from exc
    missing = [key for key in ("gyr", "acc", "sampling_rate") if key not in arrays]
    if missing:
        raise LogFormatError(
            path,
            f"not a VQF recording: missing {', '.join(missing)} "
            f"(found: {', '.join(names[:12]) or 'nothing'})",
        )
    rate_hz = as_rate_hz(path, "sampling_rate", arrays["sampling_rate"])
    gyro = as_columns(path, "gyr", arrays["gyr"], 3)
    n = gyro.shape[0]
    acc = as_columns(path, "acc", arrays["acc"], 3, n)
    mag = as_columns(path, "mag", arrays["mag"], 3, n) if "mag" in arrays else None
    with np.errstate(over="ignore", invalid="ignore"):  # absurd values become inf → invalid
        block = SampleBlock.from_si(
            np.arange(n) / rate_hz, acc_mps2=acc, gyro_radps=gyro, mag_microtesla=mag
        )
    header = {
        "source_format": "vqf-npz",
        "device": "VQF test recording",
        "sampling_rate_hz": rate_hz,
        "sample_interval_ms": 1000.0 / rate_hz,
        "data_interval_ms": 1000.0 / rate_hz,
        "keys": names,
    }
    return ArrayLogReader(path, block, header, "vqf-npz")
