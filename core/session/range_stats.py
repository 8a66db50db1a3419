"""Statistics of a selected time range of a log, per plotted channel (no Qt).

What a user reads off a stretch of a recording without exporting it to a script: the mean and
spread of each channel (a still board's gyro offsets and noise, the field strength), its extremes,
and its change from the first to the last sample (displacement, heading turned). A flag channel
gives the share of the range it was set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.session.plot_table import PLOTS, PlotSpec

SIGNIFICANT_DIGITS = 4
NO_VALUE = "–"


@dataclass(frozen=True)
class ChannelStats:
    plot: str  # the plot's short title (PlotSpec.short_title)
    channel: str  # the channel's label
    unit: str
    flag: bool  # a 0/1 lane: only ``share`` is meaningful
    mean: float
    sd: float  # sample standard deviation (n − 1)
    rms: float  # root mean square (an error channel's RMSE, as BROAD scores)
    minimum: float
    maximum: float
    change: float  # last − first value with a reading, in the range
    share: float  # flags: fraction of the samples with a reading that had it set
    count: int  # samples with a reading


def range_slice(time_s: np.ndarray, start_s: float, stop_s: float) -> slice:
    """The samples with ``start_s ≤ t ≤ stop_s`` (``time_s`` non-decreasing)."""
    start_s, stop_s = sorted((float(start_s), float(stop_s)))
    lo = int(np.searchsorted(time_s, start_s, side="left"))
    hi = int(np.searchsorted(time_s, stop_s, side="right"))
    return slice(lo, max(lo, hi))


def _one(values: np.ndarray, spec: PlotSpec, label: str) -> ChannelStats:
    # A handful of passes, no mask unless a value is missing: a range over an hour's log is
    # 900 000 samples in each of ~45 channels, recomputed as the range is dragged.
    total = float(np.sum(values))
    finite = values if np.isfinite(total) else values[np.isfinite(values)]
    n = int(finite.size)
    nan = float("nan")
    if not n:
        return ChannelStats(
            spec.short_title, label, spec.unit, spec.lanes, nan, nan, nan, nan, nan, nan, nan, 0
        )
    mean = (total if finite is values else float(np.sum(finite))) / n
    deviation = finite - mean
    sd = (
        float(np.sqrt(np.dot(deviation, deviation) / (n - 1))) if n > 1 else nan
    )  # two-pass: no cancellation
    rms = float(np.sqrt(np.dot(finite, finite) / n))
    share = float(np.count_nonzero(finite > 0.5)) / n if spec.lanes else nan
    return ChannelStats(
        spec.short_title,
        label,
        spec.unit,
        spec.lanes,
        mean,
        sd,
        rms,
        float(finite.min()),
        float(finite.max()),
        float(finite[-1] - finite[0]),
        share,
        n,
    )


def channel_statistics(
    column_of, index: slice, specs: tuple[PlotSpec, ...] = PLOTS
) -> list[ChannelStats]:
    """One row per plotted channel (plot-table order; dashed reference lines that are constants,
    such as a threshold, are left out), ``column_of(name)`` giving a display-frame column."""
    rows = []
    for spec in specs:
        for channel in spec.channels:
            if not channel.statistics:
                continue
            values = np.asarray(column_of(channel.column), dtype=float)[index]
            rows.append(_one(values, spec, channel.label))
    return rows


def significant(value: float, digits: int = SIGNIFICANT_DIGITS) -> str:
    """``value`` to ``digits`` significant digits ("%g"); NaN → "–"; no "-0"."""
    if not np.isfinite(value):
        return NO_VALUE
    text = f"{value:.{digits}g}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def stats_table_text(
    rows: list[ChannelStats], start_s: float, stop_s: float, samples: int, trajectory: str = ""
) -> str:
    """The statistics as tab-separated text with a header line (what Copy puts on the clipboard,
    ready for a spreadsheet); ``trajectory``, a line about the range's path, as a comment."""
    lines = [f"# range {start_s:.6f} s to {stop_s:.6f} s, {samples} samples"]
    if trajectory:
        lines.append(f"# trajectory: {trajectory}")
    lines.append("plot\tchannel\tunit\tmean\tsd\trms\tmin\tmax\tchange\tshare set")
    for row in rows:
        if row.flag:
            lines.append(f"{row.plot}\t{row.channel}\t\t\t\t\t\t\t\t{significant(row.share)}")
        else:
            cells = [
                significant(v)
                for v in (row.mean, row.sd, row.rms, row.minimum, row.maximum, row.change)
            ]
            lines.append("\t".join([row.plot, row.channel, row.unit, *cells, ""]))
    return "\n".join(lines) + "\n"
