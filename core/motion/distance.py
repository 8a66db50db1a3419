"""How far a dead-reckoned trajectory went, and how far from its start it ended.

The figures people quote for dead reckoning: the path length, the distance from start to end (a
walk that returns to its start should end at 0: the loop-closure error, x-io's 82 mm on its
short walk) and that distance as a share of the path (drift "per distance travelled"). Each in 3D
and on the ground plane (E, N), since a foot's vertical swing adds path without going anywhere.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class TrajectorySummary:
    path_m: float  # length of the path, sum of |Δp|
    path_horizontal_m: float  # the same on the ground plane (E, N)
    end_to_start_m: float  # |p_last − p_first|: the loop-closure error of a return to the start
    end_to_start_horizontal_m: float
    rise_m: float  # U_last − U_first
    top_speed_mps: float  # largest |v|
    duration_s: float

    @property
    def closure_share(self) -> float:
        """end_to_start / path (NaN for a path of 0): drift as a share of the distance travelled."""
        return self.end_to_start_m / self.path_m if self.path_m > 0 else float("nan")

    def as_dict(self) -> dict:
        return {**asdict(self), "closure_share": self.closure_share}


def summarise_trajectory(
    time_s: np.ndarray, pos_m: np.ndarray, vel_mps: np.ndarray
) -> TrajectorySummary:
    """The summary of samples ``time_s`` (N,), ENU ``pos_m`` (N, 3), ``vel_mps`` (N, 3); rows with a
    missing position are skipped."""
    time_s = np.asarray(time_s, dtype=float)
    pos_m = np.asarray(pos_m, dtype=float)
    vel_mps = np.asarray(vel_mps, dtype=float)
    known = np.isfinite(pos_m).all(axis=1)
    if not known.all():
        time_s, pos_m = time_s[known], pos_m[known]
    if len(pos_m) < 2:
        return TrajectorySummary(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    steps = np.diff(pos_m, axis=0)
    speed = np.linalg.norm(vel_mps, axis=1)
    speed = speed[np.isfinite(speed)]
    change = pos_m[-1] - pos_m[0]
    return TrajectorySummary(
        path_m=float(np.linalg.norm(steps, axis=1).sum()),
        path_horizontal_m=float(np.hypot(steps[:, 0], steps[:, 1]).sum()),
        end_to_start_m=float(np.linalg.norm(change)),
        end_to_start_horizontal_m=float(np.hypot(change[0], change[1])),
        rise_m=float(change[2]),
        top_speed_mps=float(speed.max()) if len(speed) else float("nan"),
        duration_s=float(time_s[-1] - time_s[0]),
    )


def summaries_between(
    time_s: np.ndarray, pos_m: np.ndarray, vel_mps: np.ndarray, spans
) -> list[TrajectorySummary]:
    """The summary of each stretch ``(start_s, stop_s)`` of ``spans`` (both ends included): the
    path between two markers, a lap, a trial within a recording."""
    time_s = np.asarray(time_s, dtype=float)
    summaries = []
    for start_s, stop_s in spans:
        rows = slice(
            int(np.searchsorted(time_s, start_s, "left")),
            int(np.searchsorted(time_s, stop_s, "right")),
        )
        summaries.append(
            summarise_trajectory(time_s[rows], np.asarray(pos_m)[rows], np.asarray(vel_mps)[rows])
        )
    return summaries


def _figure(value: float) -> str:
    """Three significant digits, without an exponent for anything a trajectory gives."""
    return f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"


def describe_trajectory(summary: TrajectorySummary) -> str:
    """One line for people: path, where it ended against its start, top speed."""
    if summary.path_m <= 0:
        return "the position did not move"
    return (
        f"path {_figure(summary.path_m)} m ({_figure(summary.path_horizontal_m)} m on the ground) · ends "
        f"{_figure(summary.end_to_start_m)} m from its start ({_figure(100 * summary.closure_share)} % of "
        f"the path) · top speed {_figure(summary.top_speed_mps)} m/s"
    )
