"""Small SVG line charts, written by hand so a report needs neither Qt nor a plotting library.

    svg = line_chart(time_s, [Series("roll", roll_deg, "#e8514a"), …], title="Attitude", unit="°")
    svg = xy_chart(east_m, north_m, title="Trajectory seen from above", unit="m")

Each series is reduced to at most two points per pixel column (its minimum and maximum, so peaks
survive), NaN breaks a line, and the axes get round tick values. Every text is escaped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import numpy as np

WIDTH_PX, HEIGHT_PX = 760, 230
MARGIN = {"left": 64, "right": 16, "top": 28, "bottom": 40}
AXIS_COLOUR, GRID_COLOUR, TEXT_COLOUR = "#555", "#ddd", "#222"


@dataclass(frozen=True)
class Series:
    label: str
    values: np.ndarray
    colour: str
    dashed: bool = False


def nice_ticks(low: float, high: float, count: int = 5) -> list[float]:
    """Round values (1, 2 or 5 × 10ⁿ apart) covering [low, high], about ``count`` of them."""
    if not (math.isfinite(low) and math.isfinite(high)):
        return []
    if high <= low:
        high, low = low + 0.5, low - 0.5
    raw = (high - low) / max(count, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    first = math.ceil(low / step) * step
    ticks, value = [], first
    while value <= high + step * 1e-9:
        ticks.append(0.0 if abs(value) < step * 1e-9 else value)
        value += step
    return ticks


def _tick_text(value: float, ticks: list[float]) -> str:
    step = abs(ticks[1] - ticks[0]) if len(ticks) > 1 else 1.0
    decimals = max(0, -math.floor(math.log10(step))) if step > 0 else 0
    return f"{value:.{decimals}f}"


def _reduce(x: np.ndarray, y: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """At most two points (min and max, in time order) per pixel column; NaN kept as breaks."""
    if len(x) <= 2 * columns:
        return x, y
    span = x[-1] - x[0]
    if not span > 0:
        return x[: 2 * columns], y[: 2 * columns]
    bins = np.minimum(((x - x[0]) / span * columns).astype(int), columns - 1)
    keep = []
    starts = np.flatnonzero(np.r_[True, np.diff(bins) != 0])
    stops = np.r_[starts[1:], len(x)]
    for a, b in zip(starts, stops):
        chunk = y[a:b]
        finite = np.isfinite(chunk)
        if not finite.any():
            keep.append(a)  # a gap stays a gap
            continue
        lo, hi = a + int(np.nanargmin(chunk)), a + int(np.nanargmax(chunk))
        keep += sorted({lo, hi})
    keep = np.asarray(keep)
    return x[keep], y[keep]


MAX_PATH_POINTS = 4000  # a map's path: every k-th point (a 1 mm step is invisible at report size)


def _thin(values: np.ndarray) -> np.ndarray:
    step = max(1, math.ceil(len(values) / MAX_PATH_POINTS))
    return values if step == 1 else np.r_[values[::step], values[-1:]]


def _paths(xs: np.ndarray, ys: np.ndarray) -> list[str]:
    """SVG path data, one "M…L…" run per stretch without NaN."""
    good = np.isfinite(xs) & np.isfinite(ys)
    runs, current = [], []
    for x, y, ok in zip(xs.tolist(), ys.tolist(), good.tolist()):
        if ok:
            current.append(f"{'M' if not current else 'L'}{x:.1f},{y:.1f}")
        elif current:
            runs.append("".join(current))
            current = []
    if current:
        runs.append("".join(current))
    return runs


def _frame(title: str, unit: str, x_ticks, y_ticks, to_px, to_py, x_label: str) -> list[str]:
    left, top = MARGIN["left"], MARGIN["top"]
    right, bottom = WIDTH_PX - MARGIN["right"], HEIGHT_PX - MARGIN["bottom"]
    parts = [
        f'<text x="{left}" y="18" font-size="13" font-weight="bold" fill="{TEXT_COLOUR}">'
        f"{escape(title)}{f' ({escape(unit)})' if unit else ''}</text>"
    ]
    for value in y_ticks:
        y = to_py(value)
        parts.append(
            f'<line x1="{left}" y1="{y:.1f}" x2="{right}" y2="{y:.1f}" stroke="{GRID_COLOUR}"/>'
        )
        parts.append(
            f'<text x="{left - 6}" y="{y + 4:.1f}" font-size="11" text-anchor="end" fill="{TEXT_COLOUR}">'
            f"{_tick_text(value, y_ticks)}</text>"
        )
    for value in x_ticks:
        x = to_px(value)
        parts.append(
            f'<line x1="{x:.1f}" y1="{top}" x2="{x:.1f}" y2="{bottom}" stroke="{GRID_COLOUR}"/>'
        )
        parts.append(
            f'<text x="{x:.1f}" y="{bottom + 15}" font-size="11" text-anchor="middle" fill="{TEXT_COLOUR}">'
            f"{_tick_text(value, x_ticks)}</text>"
        )
    parts.append(
        f'<rect x="{left}" y="{top}" width="{right - left}" height="{bottom - top}" fill="none" '
        f'stroke="{AXIS_COLOUR}"/>'
    )
    parts.append(
        f'<text x="{(left + right) / 2:.1f}" y="{HEIGHT_PX - 6}" font-size="11" text-anchor="middle" '
        f'fill="{TEXT_COLOUR}">{escape(x_label)}</text>'
    )
    return parts


def _legend(series) -> list[str]:
    parts, x = [], WIDTH_PX - MARGIN["right"]
    for s in reversed(series):
        text = escape(s.label)
        x -= 8 * len(s.label) + 26
        parts.append(
            f'<line x1="{x}" y1="14" x2="{x + 14}" y2="14" stroke="{s.colour}" stroke-width="2"/>'
            f'<text x="{x + 18}" y="18" font-size="11" fill="{TEXT_COLOUR}">{text}</text>'
        )
    return parts


def _range(values: list[np.ndarray]) -> tuple[float, float]:
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if len(v)]
    if not finite:
        return 0.0, 1.0
    low, high = min(float(v.min()) for v in finite), max(float(v.max()) for v in finite)
    pad = 0.05 * (high - low) if high > low else 0.5
    return low - pad, high + pad


def _svg(parts: list[str], title: str) -> str:
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH_PX}" height="{HEIGHT_PX}" '
        f'viewBox="0 0 {WIDTH_PX} {HEIGHT_PX}" role="img" aria-label="{escape(title)}" '
        f'font-family="sans-serif">' + "".join(parts) + "</svg>"
    )


def line_chart(
    time_s, series: list[Series], title: str, unit: str = "", x_label: str = "time (s)"
) -> str:
    """Series against time, sharing one y axis."""
    t = np.asarray(time_s, dtype=float)
    left, right = MARGIN["left"], WIDTH_PX - MARGIN["right"]
    top, bottom = MARGIN["top"], HEIGHT_PX - MARGIN["bottom"]
    t0, t1 = (float(t[0]), float(t[-1])) if len(t) > 1 and t[-1] > t[0] else (0.0, 1.0)
    y0, y1 = _range([np.asarray(s.values, dtype=float) for s in series])
    to_px = lambda v: left + (v - t0) / (t1 - t0) * (right - left)
    to_py = lambda v: bottom - (v - y0) / (y1 - y0) * (bottom - top)
    parts = _frame(title, unit, nice_ticks(t0, t1, 8), nice_ticks(y0, y1, 5), to_px, to_py, x_label)
    for s in series:
        x, y = _reduce(t, np.asarray(s.values, dtype=float), right - left)
        dash = ' stroke-dasharray="5,3"' if s.dashed else ""
        for d in _paths(to_px(x), to_py(y)):
            parts.append(
                f'<path d="{d}" fill="none" stroke="{s.colour}" stroke-width="1.3"{dash}>'
                f"<title>{escape(s.label)}</title></path>"
            )
    return _svg(parts + _legend(series), title)


def xy_chart(
    x,
    y,
    title: str,
    unit: str = "m",
    x_label: str = "east (m)",
    colour: str = "#2a6fdb",
    other: tuple | None = None,
) -> str:
    """A path in a plane with equal scales on both axes (a map), its start marked; ``other``:
    (x, y, label, colour) of a second path, dashed (a reference)."""
    x, y = _thin(np.asarray(x, dtype=float)), _thin(np.asarray(y, dtype=float))
    left, right = MARGIN["left"], WIDTH_PX - MARGIN["right"]
    top, bottom = MARGIN["top"], HEIGHT_PX - MARGIN["bottom"]
    xs = [x] + ([np.asarray(other[0], dtype=float)] if other else [])
    ys = [y] + ([np.asarray(other[1], dtype=float)] if other else [])
    x0, x1 = _range(xs)
    y0, y1 = _range(ys)
    scale = min(
        (right - left) / (x1 - x0), (bottom - top) / (y1 - y0)
    )  # metres per pixel, the same both ways
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    to_px = lambda v: (left + right) / 2 + (v - cx) * scale
    to_py = lambda v: (top + bottom) / 2 - (v - cy) * scale
    half_w, half_h = (right - left) / 2 / scale, (bottom - top) / 2 / scale
    parts = _frame(
        title,
        unit,
        nice_ticks(cx - half_w, cx + half_w, 8),
        nice_ticks(cy - half_h, cy + half_h, 4),
        to_px,
        to_py,
        x_label,
    )
    legend = [Series("estimate", x, colour)]
    if other:
        ox, oy, label, other_colour = other
        ox, oy = _thin(np.asarray(ox, dtype=float)), _thin(np.asarray(oy, dtype=float))
        for d in _paths(to_px(np.asarray(ox, dtype=float)), to_py(np.asarray(oy, dtype=float))):
            parts.append(
                f'<path d="{d}" fill="none" stroke="{other_colour}" stroke-width="1.3" '
                f'stroke-dasharray="5,3"><title>{escape(label)}</title></path>'
            )
        legend.append(Series(label, ox, other_colour, dashed=True))
    for d in _paths(to_px(x), to_py(y)):
        parts.append(
            f'<path d="{d}" fill="none" stroke="{colour}" stroke-width="1.5"><title>estimate</title></path>'
        )
    start = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    if len(start):
        parts.append(
            f'<circle cx="{to_px(x[start[0]]):.1f}" cy="{to_py(y[start[0]]):.1f}" r="4" fill="#5cb85c">'
            f"<title>start</title></circle>"
        )
        parts.append(
            f'<circle cx="{to_px(x[start[-1]]):.1f}" cy="{to_py(y[start[-1]]):.1f}" r="4" fill="#e8514a">'
            f"<title>end</title></circle>"
        )
    return _svg(parts + _legend(legend), title)
