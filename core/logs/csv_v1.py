"""CSV v1: the log a recording writes and a replay reads (``interfaces.md``, "Log file, CSV v1").

Layout::

    # imuscope log v1
    # device: PhidgetSpatial 3/3/3 1056
    # key: value            (text, or compact JSON for numbers, lists and dicts)
    time_s,acc_x_g,…,mag_z_gauss[,true_qw,…,true_pos_z_m,moving][,extra…],flags
    0.004,0.0012,-0.0031,1.0004,0.05,-0.02,0.11,0.212,-0.031,-0.431,

Decisions made here (the spec leaves them open; the writer and the reader keep them):

- **Numbers.** Fixed decimals: time 1 µs (``%.6f``), acc 1 µg, gyro 1e-4 °/s, mag 1 µG,
  quaternion 1e-8, position 1 µm; extra numeric columns ``%.9g``. NaN and ±inf are written as an
  empty cell (= no value).
- **Flags (saturation).** The writer always ends a row with a ``flags`` cell: the letters
  ``a``, ``g``, ``m`` mark a group (acc, gyro, mag) whose values are present but not valid —
  the 1056 saturated, so the clamped value is kept for plotting but excluded from processing. A
  group that is simply missing is written as empty cells and needs no flag. The reader accepts
  files without a ``flags`` column (the spec's minimal form). Keeping ``flags`` last also means a
  row cut short by a crash always has fewer cells than the header, so it is detected.
- **Validity on reading.** A sensor group is invalid in a row when any of its cells is empty (or
  ``nan``) or its letter is in ``flags``. Present values of a partly empty group are kept.
- **NaN / inf text.** ``nan`` in a cell means "no value", like an empty cell. ``inf`` in a sensor
  or ground-truth cell is treated as missing too (a 1056 cannot report it; the row stays usable)
  and one warning is recorded. ``time_s`` must be a finite number in every row: an empty,
  ``nan`` or ``inf`` time is an error.
- **Time.** Non-decreasing; equal timestamps (zero Δt) are kept; a step backwards is an error
  naming the line.
- **Truncation.** A last line without a newline and with fewer cells than the header is dropped
  with a warning in ``reader.warnings`` (a recording killed mid-write still loads). A short
  line anywhere else is an error. A truncated ``.csv.gz`` reads up to its last complete line.
- **Unknown columns** are kept in ``block.extra`` as float arrays (text in them becomes NaN,
  with a warning); they never cause an error.
- **Header values** come back as JSON when they parse as JSON (``serial: 301234`` reads as the
  int 301234; use ``str()`` where text is wanted), else as the stripped text.
- ``.csv.gz`` output is chosen by the file name; input compression is detected from content.

This module is the layout both sides share: the magic line, the column names and groups, the
flag letters. The writer is ``imuscope.core.logs.csv_v1_writer``, the reader ``imuscope.core.logs.csv_v1_reader``.
"""

MAGIC_LINE = "# imuscope log v1"

TIME_COLUMN = "time_s"
FLAGS_COLUMN = "flags"
SENSOR_COLUMNS = {
    "acc": ("acc_x_g", "acc_y_g", "acc_z_g"),
    "gyro": ("gyro_x_dps", "gyro_y_dps", "gyro_z_dps"),
    "mag": ("mag_x_gauss", "mag_y_gauss", "mag_z_gauss"),
}
SENSOR_FIELDS = {"acc": "acc_g", "gyro": "gyro_dps", "mag": "mag_gauss"}
FLAG_LETTERS = {"acc": "a", "gyro": "g", "mag": "m"}
TRUTH_COLUMNS = {
    "true_quat": ("true_qw", "true_qx", "true_qy", "true_qz"),
    "true_pos_m": ("true_pos_x_m", "true_pos_y_m", "true_pos_z_m"),
    "moving": ("moving",),
}
BASE_COLUMNS = (
    (TIME_COLUMN,) + SENSOR_COLUMNS["acc"] + SENSOR_COLUMNS["gyro"] + SENSOR_COLUMNS["mag"]
)
TRUTH_COLUMN_LIST = (
    TRUTH_COLUMNS["true_quat"] + TRUTH_COLUMNS["true_pos_m"] + TRUTH_COLUMNS["moving"]
)
KNOWN_COLUMNS = frozenset(BASE_COLUMNS + TRUTH_COLUMN_LIST + (FLAGS_COLUMN,))
