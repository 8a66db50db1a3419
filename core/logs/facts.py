"""What a log holds, in a few facts: its format, length, sample interval, each sensor's share of
valid readings, whether it carries a reference, its markers and its header as written. What
``imuscope info`` prints and the window's Information dialog shows for a replay."""

from __future__ import annotations

import numpy as np

from core.log_columns import MARKER_COLUMN
from core.samples import SampleBlock
from core.truth import reference_names


def valid_readings(block: SampleBlock) -> dict[str, str]:
    """Sensor → "count (share %)" of the samples with a valid reading."""
    return {name: f"{np.count_nonzero(valid):,} ({100 * np.mean(valid):.1f} %)" if len(block) else "–"
            for name, valid in (("accelerometer", block.acc_valid), ("gyroscope", block.gyro_valid),
                                ("compass", block.mag_valid))}


def log_facts(path, header: dict, block: SampleBlock, log_format: str | None = None) -> dict:
    """The facts of the log at ``path`` with ``header`` and samples ``block`` (JSON types)."""
    steps = np.diff(block.time_s)
    reference = reference_names(block)
    markers = block.extra.get(MARKER_COLUMN)
    facts = {
        "file": str(path),
        "format": log_format,
        "samples": len(block),
        "duration_s": round(block.duration_s, 3),
        "sample interval_ms": {"median": round(1e3 * float(np.median(steps)), 4) if len(steps) else None,
                               "longest step": round(1e3 * float(steps.max()), 4) if len(steps) else None},
        "valid readings": valid_readings(block),
        "reference": " and ".join(reference) or "none",
        "markers": int(np.count_nonzero(np.isfinite(markers) & (markers > 0))) if markers is not None else 0,
        "header": dict(header),
    }
    if log_format is None:
        del facts["format"]
    return facts
