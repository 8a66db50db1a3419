"""What a log holds, in a few facts: its format, length, sample interval, each sensor's share of
valid readings, whether it carries a reference, its markers (with the notes kept beside the log,
``imuscope.core.logs.markers``) and its header as written. What ``imuscope info`` prints and the window's
Information dialog shows for a replay."""

from __future__ import annotations

import numpy as np

from imuscope.core.logs.markers import log_markers, marker_record
from imuscope.core.samples import SampleBlock
from imuscope.core.analysis.truth import reference_names


def valid_readings(block: SampleBlock) -> dict[str, str]:
    """Sensor → "count (share %)" of the samples with a valid reading."""
    return {
        name: f"{np.count_nonzero(valid):,} ({100 * np.mean(valid):.1f} %)" if len(block) else "–"
        for name, valid in (
            ("accelerometer", block.acc_valid),
            ("gyroscope", block.gyro_valid),
            ("compass", block.mag_valid),
        )
    }


def log_facts(path, header: dict, block: SampleBlock, log_format: str | None = None) -> dict:
    """The facts of the log at ``path`` with ``header`` and samples ``block`` (JSON types)."""
    steps = np.diff(block.time_s)
    reference = reference_names(block)
    markers, markers_problem = log_markers(block, path)
    facts = {
        "file": str(path),
        "format": log_format,
        "samples": len(block),
        "duration_s": round(block.duration_s, 3),
        "sample interval_ms": {
            "median": round(1e3 * float(np.median(steps)), 4) if len(steps) else None,
            "longest step": round(1e3 * float(steps.max()), 4) if len(steps) else None,
        },
        "valid readings": valid_readings(block),
        "reference": " and ".join(reference) or "none",
        "markers": len(markers),
        "header": dict(header),
    }
    if markers:
        facts["marker list"] = [marker_record(m) for m in markers]
    if markers_problem:
        facts["markers file problem"] = markers_problem
    if log_format is None:
        del facts["format"]
    return facts
