"""Log files: the CSV v1 log imuscope writes, and the public formats it imports.

``open_log(path)`` tells the format from the file's *content* (magic bytes and header text, never
the extension) and returns a reader (see :class:`~imuscope.core.logs.base.LogReader`):

========== ====================================================================
format     detected by
========== ====================================================================
csv-v1     text starting ``# imuscope log v1`` (or a column header with time_s)
xio-csv    text whose header starts ``Time (s),`` with x-io "Sensor Axis (unit)" columns
broad-mat  ``MATLAB 5.0 MAT-file`` header (BROAD benchmark keys)
broad-hdf5 HDF5 signature ``\\x89HDF\\r\\n\\x1a\\n`` at 0, 512, 1024, 2048 (MATLAB v7.3, h5py)
vqf-npz    zip signature ``PK\\x03\\x04`` holding ``.npy`` members (numpy ``.npz``, no pickle)
asl-csv    ``#timestamp [ns],w_RS_S_x …`` (EuRoC / TUM-VI ``imu0/data.csv``)
sensor-    ``time,seconds_elapsed,z,y,x`` (a Sensor Logger CSV: its folder is read)
logger
phyphox    ``"Time (s)","Gyroscope x (rad/s)"…`` (a phyphox table)
xsens-txt  tab-separated with ``PacketCounter``/``SampleTimeFine`` and ``Gyr_X`` (MT Manager)
repoimu-   ``Time (s);Vicon Orientation;…`` then ``;W;X;Y;Z;…`` (RepoIMU)
csv
rosbag     ``#ROSBAG V2.0`` (ROS 1), SQLite or MCAP magic (ROS 2), read with ``rosbags``
========== ====================================================================

A folder or a zip that is a multi-file export (EuRoC/TUM-VI, Sensor Logger, phyphox, x-IMU3 GUI,
NGIMU, a ROS 2 bag folder: :mod:`imuscope.core.logs.exports`) is ONE recording: ``open_log`` reads it
whole, each sensor interpolated onto the gyroscope's time base (:mod:`imuscope.core.logs.merge`).
Every read is checked for likely unit mistakes (:mod:`imuscope.core.logs.checks`): what they find is in
``reader.warnings``.

Text formats may be gzip-compressed (detected from ``\\x1f\\x8b``). ``read_log(path)`` returns the
whole log as one SampleBlock; large CSV logs should be streamed with
``reader.iter_blocks(chunk_samples, start_s=None)`` (memory stays at a few MB whatever the file
size; ``start_s`` on a plain CSV file bisects the file instead of reading up to it), and
``reader.end_time_s()`` gives the last time cheaply when it can (plain CSV, array formats).
Every problem with a file is a :class:`imuscope.core.errors.LogFormatError` naming file, line and problem.
"""

from __future__ import annotations

import os

from imuscope.core.errors import LogFormatError
from imuscope.core.logs.base import DEFAULT_CHUNK_SAMPLES, ArrayLogReader, BaseLogReader, LogReader
from imuscope.core.logs.csv_v1_reader import CsvV1Reader, looks_like_csv_v1
from imuscope.core.logs.csv_v1_writer import CsvV1Writer, write_log
from imuscope.core.logs.textio import GZIP_MAGIC, read_head

FORMATS = (
    "csv-v1",
    "xio-csv",
    "broad-mat",
    "broad-hdf5",
    "vqf-npz",
    "asl-csv",
    "sensor-logger",
    "phyphox",
    "xsens-txt",
    "repoimu-csv",
    "rosbag",
)
FOLDER_FORMATS = ("asl", "rosbag", "sensor-logger", "ximu3-export", "ngimu-export", "phyphox")

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
ZIP_SIGNATURE = b"PK\x03\x04"
EMPTY_ZIP_SIGNATURE = b"PK\x05\x06"
MAT5_TEXT = b"MATLAB 5.0 MAT-file"
ROS1_MAGIC = b"#ROSBAG V2.0"
SQLITE_MAGIC = b"SQLite format 3\x00"
MCAP_MAGIC = b"\x89MCAP0\r\n"


def detect_format(path) -> str:
    """The format name of the file at ``path``, from its content. Raises LogFormatError."""
    from imuscope.core.files.inputs import open_regular

    path = os.fspath(path)
    if os.path.isdir(path):
        from imuscope.core.logs.exportfiles import ExportFiles
        from imuscope.core.logs.exports import export_kind

        kind = export_kind(ExportFiles(path))
        if kind is None:
            raise LogFormatError(
                path, f"a folder that is no known multi-file export ({', '.join(FOLDER_FORMATS)})"
            )
        return kind
    try:
        with open_regular(path) as raw:  # a FIFO or a device is named and refused, never waited on
            head = raw.read(4096)
    except OSError as exc:
        raise LogFormatError(path, f"cannot open: {exc.strerror or exc}") from exc
    if not head:
        raise LogFormatError(path, "empty file")
    # HDF5 puts its signature at 0 or after a user block of 512, 1024, 2048… bytes (MATLAB v7.3: 512)
    if any(head[offset : offset + 8] == HDF5_SIGNATURE for offset in (0, 512, 1024, 2048)):
        return "broad-hdf5"
    if head.startswith(MAT5_TEXT):
        return "broad-mat"
    if head.startswith(b"MATLAB 7.3 MAT-file"):
        return "broad-hdf5"
    if head.startswith(ZIP_SIGNATURE) or head.startswith(EMPTY_ZIP_SIGNATURE):
        return _zip_kind(path)
    if head.startswith(ROS1_MAGIC) or head.startswith(SQLITE_MAGIC) or head.startswith(MCAP_MAGIC):
        return "rosbag"
    if head.startswith(GZIP_MAGIC):
        head = read_head(path, 65536)
        if not head:
            raise LogFormatError(path, "empty file (an empty gzip stream)")
    else:
        head = read_head(path, 65536)
    text = head.decode("utf-8", errors="replace")
    if looks_like_csv_v1(text):
        return "csv-v1"
    from imuscope.core.logs.xio import looks_like_xio

    if looks_like_xio(text):
        return "xio-csv"
    kind = _text_kind(text)
    if kind:
        return kind
    if b"\x00" in head[:4096]:  # an image or an archive dropped by mistake: no "first line" to show
        raise LogFormatError(
            path, f"a binary file that is none of the supported log formats ({', '.join(FORMATS)})"
        )
    first = next((line.strip() for line in text.splitlines() if line.strip()), "")
    shown = first[:60] + ("…" if len(first) > 60 else "")
    raise LogFormatError(
        path,
        f"unknown log format (first line {shown!r}); expected one of {', '.join(FORMATS)}",
        line=1,
    )


def _zip_kind(path) -> str:
    """A zip: numpy's .npz (``.npy`` members), or a multi-file export zipped."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
    except Exception:  # noqa: BLE001 — zipfile raises many types on bad bytes
        return "vqf-npz"  # its reader names the problem
    if not names or any(n.endswith(".npy") for n in names):
        return "vqf-npz"
    from imuscope.core.logs.exportfiles import ExportFiles
    from imuscope.core.logs.exports import export_kind

    files = ExportFiles(path)
    try:
        kind = export_kind(files)
    finally:
        files.close()
    if kind is None:
        shown = ", ".join(names[:8]) + ("…" if len(names) > 8 else "")
        raise LogFormatError(
            path,
            f"a zip that is neither a numpy .npz nor a known export "
            f"({', '.join(FOLDER_FORMATS)}); it holds {shown}",
        )
    return kind


def _starts_with(path, signature: bytes) -> bool:
    with open(path, "rb") as raw:
        return raw.read(len(signature)) == signature


def _text_kind(text: str) -> str | None:
    from imuscope.core.logs.asl import looks_like_asl_imu
    from imuscope.core.logs.phyphox import looks_like_phyphox
    from imuscope.core.logs.repoimu import looks_like_repoimu
    from imuscope.core.logs.sensorlogger import looks_like_sensor_logger
    from imuscope.core.logs.xsens import looks_like_xsens

    for kind, test in (
        ("asl-csv", looks_like_asl_imu),
        ("sensor-logger", looks_like_sensor_logger),
        ("phyphox", looks_like_phyphox),
        ("xsens-txt", looks_like_xsens),
        ("repoimu-csv", looks_like_repoimu),
    ):
        if test(text):
            return kind
    return None


def open_log(path, column_map=None) -> LogReader:
    """A reader for the log at ``path`` (format detected from content; a folder or zip that is a
    multi-file export is one recording), its data checked (``imuscope.core.logs.checks``: warnings).
    ``column_map``: a map file's path or a ColumnMap (``imuscope.core.logs.column_map``) to read a CSV with
    instead. Raises LogFormatError."""
    if (
        column_map is not None
    ):  # used for every file whose header it fits; others are read as they are
        from imuscope.core.logs.column_map import (
            ColumnMap,
            load_column_map,
            read_header_columns,
            read_mapped,
        )

        cmap = column_map if isinstance(column_map, ColumnMap) else load_column_map(column_map)
        columns = read_header_columns(path, cmap) if os.path.isfile(path) else None
        if columns is not None and cmap.fits(columns):
            reader = read_mapped(path, cmap)
        else:
            try:
                reader = _open_unchecked(path)
            except LogFormatError:
                if not os.path.isfile(path):
                    raise
                reader = read_mapped(path, cmap)  # names the column the file lacks
    else:
        reader = _open_unchecked(path)
    from imuscope.core.logs.checks import check_reader

    check_reader(reader)
    return reader


def _open_unchecked(path) -> LogReader:
    path = os.fspath(path)
    kind = detect_format(path)
    if (
        kind in FOLDER_FORMATS
        and (os.path.isdir(path) or _starts_with(path, ZIP_SIGNATURE))
        and kind != "rosbag"
    ):
        from imuscope.core.logs.exportfiles import ExportFiles
        from imuscope.core.logs.exports import read_export

        files = ExportFiles(path)
        try:
            return read_export(path, files, kind)
        finally:
            files.close()
    if kind == "sensor-logger":  # one file of an export: the export it belongs to
        from imuscope.core.logs.exportfiles import ExportFiles
        from imuscope.core.logs.sensorlogger import read_sensor_logger

        folder = os.path.dirname(os.path.abspath(path))
        return read_sensor_logger(folder, ExportFiles(folder))
    simple = {
        "asl-csv": ("imuscope.core.logs.asl", "read_asl"),
        "phyphox": ("imuscope.core.logs.phyphox", "read_phyphox"),
        "xsens-txt": ("imuscope.core.logs.xsens", "read_xsens"),
        "repoimu-csv": ("imuscope.core.logs.repoimu", "read_repoimu"),
        "rosbag": ("imuscope.core.logs.rosbag", "read_rosbag"),
    }
    if kind in simple:
        import importlib

        module, function = simple[kind]
        return getattr(importlib.import_module(module), function)(path)
    if kind == "csv-v1":
        return CsvV1Reader(path)
    if kind == "xio-csv":
        from imuscope.core.logs.xio import XioCsvReader

        return XioCsvReader(path)
    if kind == "broad-mat":
        from imuscope.core.logs.broad import read_broad_mat

        return read_broad_mat(path)
    if kind == "broad-hdf5":
        from imuscope.core.logs.broad import read_broad_hdf5

        return read_broad_hdf5(path)
    from imuscope.core.logs.vqf_npz import read_vqf_npz

    return read_vqf_npz(path)


def read_log(path):
    """The whole log at ``path`` as one SampleBlock (use ``open_log(path).header`` for metadata)."""
    return open_log(path).read_all()


__all__ = [
    "DEFAULT_CHUNK_SAMPLES",
    "FOLDER_FORMATS",
    "FORMATS",
    "ArrayLogReader",
    "BaseLogReader",
    "CsvV1Reader",
    "CsvV1Writer",
    "LogFormatError",
    "LogReader",
    "detect_format",
    "open_log",
    "read_log",
    "write_log",
]
