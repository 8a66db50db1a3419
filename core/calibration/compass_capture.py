"""Live compass capture for the wizard: a bounded buffer of readings, refitted at display rate.

Readings arrive in blocks; the buffer keeps coverage like MotionCal's (a new reading replaces the
oldest of the most crowded place), the live grade follows :func:`imuscope.core.calibration.compass.grade`,
and ``result()`` is the batch verdict (:func:`imuscope.core.calibration.compass.evaluate`) on everything seen.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.calibration.compass import (
    CompassResult,
    coverage_reason,
    evaluate,
    grade,
    soft_iron_note,
    thinned_index,
    unique_in_order,
)
from imuscope.core.calibration.compass_coverage import (
    counts_of,
    coverage_directions,
    implausible_field_reason,
    jackknife_offset_sigma,
)
from imuscope.core.calibration.compass_fit import (
    MIN_POINTS,
    EllipsoidFit,
    fit_ellipsoid,
    fit_hard_iron,
)
from imuscope.core.calibration.compass_quality import (
    EARTH_FIELD_RANGE_GAUSS,
    N_REGIONS,
    CompassMetrics,
    QualityGate,
    compute_metrics,
    gaps_pct,
    region_index,
)
from imuscope.core.errors import CalibrationError
from imuscope.core.samples import SampleBlock

NEIGHBOUR_RADIUS_REL = 0.15  # live buffer: readings closer than 15 % of |B| crowd each other


class CompassCapture:
    """Live capture for the wizard: readings arrive in blocks; a bounded buffer keeps coverage.

    ``add(block)`` stores compass readings (with the accelerometer beside them). While the buffer
    holds fewer than ``capacity`` readings every new one is kept; once full, a new reading
    replaces the oldest reading of the most crowded region (so crowded regions thin out and new
    regions are taken in). ``update()`` refits and recomputes the metrics and the gate; call it at
    display rate, not per sample. A thinned history of every reading (time, raw field, gyro) is
    kept for the mixed-state check of ``result()``.
    """

    def __init__(
        self,
        capacity: int = 650,
        expected_field_gauss: float | None = None,
        history_limit: int = 60000,
        soft_iron: np.ndarray | None = None,
        fallback_offset_gauss: np.ndarray | None = None,
    ):
        self.capacity = int(capacity)
        self.expected_field_gauss = expected_field_gauss
        self.soft_iron = (
            soft_iron  # a profile's matrix, kept by a hard-iron result (None: identity)
        )
        self.fallback_offset_gauss = (
            fallback_offset_gauss  # the profile's offset: directions without a plausible fit
        )
        self.plausible = False  # the current fit's field strength can be the local field
        self.implausible_reason: str | None = None
        self.model: str | None = None  # what the live gate grants: "full" | "hard-iron" | None
        self.reasons: list = []  # why not (refusal reasons of the live gate)
        self.notes: list = []
        self.mag = np.zeros((0, 3))
        self.acc = np.zeros((0, 3))
        self.regions = np.zeros(0, dtype=int)
        self.gate = QualityGate()
        self.fit: EllipsoidFit | None = None
        self.metrics: CompassMetrics | None = None
        self.accepted = False
        self._history: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._history_n = 0
        self.history_limit = history_limit
        self.readings_seen = 0
        self.seen_counts: np.ndarray | None = None

    def _radius(self) -> float:
        """Field strength to scale the crowding radius: the fit's, else the expected, else 0.5 G
        (the middle of the Earth's range; a few readings' spread says nothing about it)."""
        if (
            self.fit is not None
            and EARTH_FIELD_RANGE_GAUSS[0] / 2
            < self.fit.fitted_field_gauss
            < 2 * EARTH_FIELD_RANGE_GAUSS[1]
        ):
            return float(self.fit.fitted_field_gauss)
        return float(self.expected_field_gauss or 0.5)

    def _recount(self) -> None:
        """Neighbours of every buffered reading within NEIGHBOUR_RADIUS_REL·|B| (raw space)."""
        self._rho = NEIGHBOUR_RADIUS_REL * self._radius()
        d = np.linalg.norm(self.mag[:, None, :] - self.mag[None, :, :], axis=2)
        self.neighbours = np.count_nonzero(d < self._rho, axis=1) - 1

    def add(self, block: SampleBlock) -> int:
        """Take the compass readings of a block; returns how many were valid.

        Crowding is judged in raw-field space (neighbours within a fraction of the field
        strength), not by the current fit's regions: an early, partial fit mislabels regions and
        would make the buffer throw away the only readings of a direction.
        """
        valid = block.mag_valid & np.all(np.isfinite(block.mag_gauss), axis=1)
        if not np.any(valid):
            return 0
        mag = block.mag_gauss[valid]
        acc = block.acc_g[valid] if block.has_sensor("acc") else np.full_like(mag, np.nan)
        self.readings_seen += len(mag)
        self._history.append(
            (
                block.time_s[valid],
                mag,
                block.gyro_dps[valid] if block.has_sensor("gyro") else np.full_like(mag, np.nan),
                acc,
            )
        )
        self._history_n += len(mag)
        held = len(self.mag)
        if held < 2 and len(mag):
            self.mag = np.vstack([self.mag, mag[: 2 - held]])
            self.acc = np.vstack([self.acc, acc[: 2 - held]])
            mag, acc = mag[2 - held :], acc[2 - held :]
            self._recount()
        if not hasattr(self, "neighbours") or len(self.neighbours) != len(self.mag):
            self._recount()
        buf_mag = np.zeros((self.capacity, 3))
        buf_acc = np.full((self.capacity, 3), np.nan)
        order = np.zeros(
            self.capacity, dtype=np.int64
        )  # arrival number: the oldest is evicted first
        neighbours = np.zeros(self.capacity, dtype=np.int64)
        n = len(self.mag)
        buf_mag[:n], buf_acc[:n], neighbours[:n] = self.mag, self.acc, self.neighbours
        order[:n] = getattr(self, "_order", np.arange(n))[:n]
        serial = int(order[:n].max()) + 1 if n else 0
        rho = self._rho
        for reading, acc_row in zip(mag, acc):
            close = np.linalg.norm(buf_mag[:n] - reading, axis=1) < rho
            crowd = int(np.count_nonzero(close))
            if n < self.capacity:
                slot = n
                n += 1
            else:
                worst = neighbours[:n].max()
                candidates = np.flatnonzero(neighbours[:n] == worst)
                victim = int(candidates[np.argmin(order[candidates])])
                if crowd >= worst and not close[victim]:
                    continue  # the new reading is in a crowded place itself: nothing gained
                gone = np.linalg.norm(buf_mag[:n] - buf_mag[victim], axis=1) < rho
                gone[victim] = False
                neighbours[:n][gone] -= 1
                if close[victim]:
                    crowd -= 1
                close[victim] = False
                slot = victim
            neighbours[: len(close)][close] += 1
            buf_mag[slot], buf_acc[slot], neighbours[slot], order[slot] = (
                reading,
                acc_row,
                crowd,
                serial,
            )
            serial += 1
        self.mag, self.acc, self.neighbours, self._order = (
            buf_mag[:n],
            buf_acc[:n],
            neighbours[:n],
            order[:n],
        )
        self.regions = self._region_of(self.mag)
        return int(valid.sum())

    def _directions(self, mag: np.ndarray) -> np.ndarray:
        """Field directions of raw readings: through the fit when it is plausible, else the raw
        readings themselves (minus the profile's offset): never through a fit that blows noise up
        into a sphere."""
        return coverage_directions(
            mag,
            self.fit.correction if self.fit is not None and self.plausible else None,
            self.fallback_offset_gauss,
        )

    def _region_of(self, mag: np.ndarray) -> np.ndarray:
        return region_index(self._directions(mag)) if len(mag) else np.zeros(0, dtype=int)

    def update(self) -> CompassMetrics | None:
        """Refit on the buffer; recompute coverage, metrics and the live grade. None until 40 readings.

        The grade follows :func:`evaluate`'s rules (full with MotionCal's hysteresis, hard-iron,
        or none), on the buffer; ``result()`` judges everything seen the same way.
        """
        if len(self.mag) < MIN_POINTS["offset"]:
            return None
        try:
            self.fit = fit_ellipsoid(self.mag, expected_field_gauss=self.expected_field_gauss)
        except CalibrationError:
            return self.metrics
        self.implausible_reason = implausible_field_reason(
            self.fit.fitted_field_gauss, self.expected_field_gauss
        )
        self.plausible = self.implausible_reason is None
        self.regions = self._region_of(self.mag)
        self._recount()
        # Coverage is where the device has been: every reading seen (thinned history), in the
        # directions above; the buffer only bounds the fit's cost.
        _, history_mag, _, _ = self.history()
        self.seen_counts = counts_of(self._directions(history_mag))
        gaps = gaps_pct(self.seen_counts)
        if not self.plausible:
            self.metrics = CompassMetrics(gaps, float("nan"), float("nan"), float("nan"))
            self.gate.reset()
            self.accepted, self.model = False, None
            self.reasons = unique_in_order(
                [r for r in (coverage_reason(gaps), self.implausible_reason) if r]
            )
            self.notes = []
            return self.metrics
        self.metrics = compute_metrics(
            self.fit.correction.apply(self.mag[self.fit.inliers]), self.fit.correction.field_gauss
        )
        self.metrics.gaps_pct = gaps
        full_gate = self.gate.update(self.metrics) and self.fit.stage != "offset"
        hard_metrics = sigma = None
        if not full_gate:
            try:
                hard = fit_hard_iron(self.mag, self.soft_iron, self.expected_field_gauss)
                hard_metrics = compute_metrics(
                    hard.correction.apply(self.mag[hard.inliers]), hard.correction.field_gauss
                )
                sigma = float(
                    np.linalg.norm(
                        jackknife_offset_sigma(self.mag[hard.inliers], hard.correction.matrix)
                    )
                )
            except CalibrationError:
                pass
        if full_gate:
            self.model, self.reasons, self.notes = "full", [], []
        else:
            model, self.reasons, self.notes = grade(
                gaps, self.metrics, hard_metrics, sigma, self.fit.stage
            )
            self.model = "hard-iron" if model else None  # "full" only through the gate's hysteresis
            if model == "full":
                self.model, self.notes = "hard-iron", [soft_iron_note(gaps)]
        self.accepted = self.model is not None
        return self.metrics

    def corrected(self) -> np.ndarray:
        """Buffer readings through the current correction (raw when not fitted yet), gauss (M, 3)."""
        return self.mag.copy() if self.fit is None else self.fit.correction.apply(self.mag)

    def region_counts(self) -> np.ndarray:
        """Readings seen per region (all of them, by the current fit), (100,)."""
        if self.seen_counts is not None:
            return self.seen_counts
        return (
            np.bincount(self.regions, minlength=N_REGIONS)
            if len(self.regions)
            else np.zeros(N_REGIONS, int)
        )

    def history(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every reading seen, thinned evenly to ``history_limit``: time s, raw mag G, gyro °/s, acc g."""
        if not self._history:
            return np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
        t, m, g, a = (np.concatenate(parts) for parts in zip(*self._history))
        if len(t) > self.history_limit * 1.5:  # thin rarely, so readings are not thinned twice over
            keep = thinned_index(len(t), self.history_limit)
            t, m, g, a = t[keep], m[keep], g[keep], a[keep]
        self._history = [(t, m, g, a)]
        return t, m, g, a

    def result(self, expected_field_source: str | None = None) -> CompassResult:
        """The verdict on everything seen (the batch path on the thinned history, mixed-state
        check included) — the same answer ``imuscope calibrate compass`` gives on a log of it."""
        t, m, g, a = self.history()
        result = evaluate(
            m,
            a,
            t,
            g,
            self.expected_field_gauss,
            expected_field_source or ("entered" if self.expected_field_gauss else None),
            soft_iron=self.soft_iron,
            fallback_offset_gauss=self.fallback_offset_gauss,
        )
        result.points_used = self.readings_seen
        return result
