"""Compass coverage against what a fit gets right: the measurements behind the graded result's
thresholds (docs/calibration.md).

For captures of every kind — the simulator's scenarios (whole and cut short, several units) and
BROAD's real trials (whole, windows, the attached-magnet windows) — prints the gaps counted the
old way (through whatever the fit did) and the new way (through a plausible fit only), the error
of a hard-iron-only offset and of the full fit's offset against the truth (µT), the offset's
jackknife σ (µT), and the full fit's worst direction error over the whole sphere (°; simulator
only, where the soft iron is known).

    PYTHONPATH=. python benchmarks/bench_compass_coverage.py [--seeds 3]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from imuscope.core.calibration.compass_coverage import (
    counts_of,
    coverage_directions,
    implausible_field_reason,
    jackknife_offset_sigma,
)
from imuscope.core.calibration.compass_fit import fit_ellipsoid
from imuscope.core.calibration.compass_quality import compute_metrics, gaps_pct
from imuscope.core.errors import CalibrationError
from imuscope.core.simulator import ErrorModel, simulate
from imuscope.core.simulator.errors import resolve_errors

DATA = Path(
    os.environ.get(
        "IMUSCOPE_SHARED_DATA", Path(__file__).resolve().parents[1].parent / "shared" / "data"
    )
)
BROAD_TRIALS = {
    1: "01_undisturbed_slow_rotation_A",
    2: "02_undisturbed_slow_rotation_B",
    6: "06_undisturbed_fast_rotation_A",
    10: "10_undisturbed_slow_translation_A",
    21: "21_undisturbed_fast_combined",
    32: "32_disturbed_attached_magnet_1cm",
    34: "34_disturbed_attached_magnet_3cm",
}
MAGNET_OFFSET_UT = {32: [-6.5, -1.2, 57.8], 34: [-1.5, 0.4, 13.4]}  # data/README.md, window 50–90 s


def sim_captures(seeds):
    """(name, raw gauss (N, 3), true offset G, true soft iron S (m = S·b + h) or None)."""
    cuts = {
        "calibration-tumble": (None, 60, 45, 30, 20, 12, 8),
        "rotate": (None, 16, 8),
        "figure8": (None,),
        "walk": (None,),
        "mixed": (None,),
        "six-faces": (None,),
        "rest": (20,),
    }
    for seed in seeds:
        units = resolve_errors(ErrorModel(), seed)
        for scenario, lengths in cuts.items():
            full = simulate(scenario, None if scenario != "rest" else 20.0, seed=seed)
            for length in lengths:
                block = full if length is None else full.slice_time(0, length)
                mag = block.mag_gauss[block.mag_valid]
                name = f"sim {scenario}{'' if length is None else f' 0–{length}s'} #{seed}"
                yield name, mag, units.hard_iron_gauss, units.soft_iron


def broad_captures():
    import scipy.io

    for trial, stem in BROAD_TRIALS.items():
        path = DATA / "broad" / f"{stem}.mat"
        if not path.exists():
            continue
        d = scipy.io.loadmat(path)
        rate = float(d["sampling_rate"][0, 0])
        mag = d["imu_mag"] / 100.0  # µT → G
        t = np.arange(len(mag)) / rate
        if trial in MAGNET_OFFSET_UT:
            window = (t >= 50) & (t <= 90)
            yield (
                f"BROAD {trial} 50–90s (magnet)",
                mag[window],
                np.array(MAGNET_OFFSET_UT[trial]) / 100,
                None,
            )
            for start in (50, 70):
                window = (t >= start) & (t <= start + 20)
                yield (
                    f"BROAD {trial} {start}–{start + 20}s (magnet)",
                    mag[window],
                    np.array(MAGNET_OFFSET_UT[trial]) / 100,
                    None,
                )
            continue
        yield f"BROAD {trial} whole", mag, np.zeros(3), None
        for start, length in ((10, 10), (10, 20), (30, 40)):
            window = (t >= start) & (t < start + length)
            if np.count_nonzero(window) > 100:
                yield f"BROAD {trial} {start}–{start + length}s", mag[window], np.zeros(3), None


def worst_direction_error_deg(correction, hard, soft, field=0.5, n=4000, seed=0):
    rng = np.random.default_rng(seed)
    b = rng.normal(size=(n, 3))
    b = b / np.linalg.norm(b, axis=1, keepdims=True) * field
    corrected = correction.apply(b @ soft.T + hard)
    cos = np.sum(corrected * b, axis=1) / (np.linalg.norm(corrected, axis=1) * field)
    return float(np.degrees(np.arccos(np.clip(cos, -1, 1))).max())


def measure(name, raw, hard, soft):
    row = {"capture": name, "n": len(raw)}
    try:
        fit = fit_ellipsoid(raw)
        offset_fit = fit_ellipsoid(raw, stage="offset")
    except CalibrationError as exc:
        row["error"] = str(exc)
        return row
    plausible = implausible_field_reason(fit.fitted_field_gauss) is None
    row["field_G"] = fit.fitted_field_gauss
    row["plausible"] = plausible
    row["gaps_old"] = compute_metrics(
        fit.correction.apply(raw), fit.correction.field_gauss
    ).gaps_pct
    row["gaps_new"] = gaps_pct(
        counts_of(coverage_directions(raw, fit.correction if plausible else None))
    )
    row["stage"] = fit.stage
    row["hard_err_uT"] = float(np.linalg.norm(offset_fit.correction.offset_gauss - hard) * 100)
    row["full_err_uT"] = float(np.linalg.norm(fit.correction.offset_gauss - hard) * 100)
    row["sigma_uT"] = float(np.linalg.norm(jackknife_offset_sigma(raw)) * 100)
    offset_metrics = compute_metrics(
        offset_fit.correction.apply(raw), offset_fit.correction.field_gauss
    )
    row["hard_var_pct"] = offset_metrics.variance_pct
    row["hard_fiterr_pct"] = offset_metrics.fit_error_pct
    if soft is not None:
        row["full_dir_err_deg"] = worst_direction_error_deg(fit.correction, hard, soft)
        row["hard_dir_err_deg"] = worst_direction_error_deg(offset_fit.correction, hard, soft)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument(
        "--target-ut",
        default="1,2.5,3.5,5",
        help="offset errors a hard-iron result may have, µT (comma-separated: one line each)",
    )
    args = parser.parse_args()
    columns = (
        "n",
        "field_G",
        "gaps_old",
        "gaps_new",
        "stage",
        "hard_err_uT",
        "sigma_uT",
        "full_err_uT",
        "hard_var_pct",
        "hard_fiterr_pct",
        "hard_dir_err_deg",
        "full_dir_err_deg",
    )
    print(f"{'capture':<34}" + "".join(f"{c:>17}" for c in columns))
    captures = list(sim_captures(range(args.seeds))) + list(broad_captures())
    rows = []
    for capture in captures:
        row = measure(*capture)
        rows.append(row)
        cells = []
        for c in columns:
            v = row.get(c, "")
            cells.append(f"{v:>17.3f}" if isinstance(v, float) else f"{v!s:>17}")
        print(
            f"{row['capture']:<34}"
            + "".join(cells)
            + (f"  {row['error']}" if "error" in row else ""),
            flush=True,
        )
    for target in args.target_ut.split(","):
        leave_one_out(rows, float(target))
        leave_one_out(
            [r for r in rows if r["capture"].startswith("BROAD")], float(target), "BROAD only"
        )


def largest_safe_gaps(rows, target_ut: float) -> float:
    """The largest gaps limit (a multiple of 5 %) under which every capture's hard-iron offset
    is within target_ut of the truth."""
    best = 0.0
    for limit in np.arange(5.0, 100.0, 5.0):
        inside = [r for r in rows if "gaps_new" in r and r["gaps_new"] < limit]
        if all(r["hard_err_uT"] <= target_ut for r in inside):
            best = float(limit)
        else:
            break
    return best


def leave_one_out(rows, target_ut: float, label: str = "all") -> None:
    """Choose the hard-iron gaps limit on all captures but one, judge the one left out."""
    usable = [r for r in rows if "gaps_new" in r]
    limits, held_ok, held_in = [], 0, 0
    for i, held in enumerate(usable):
        limit = largest_safe_gaps(usable[:i] + usable[i + 1 :], target_ut)
        limits.append(limit)
        if held["gaps_new"] < limit:
            held_in += 1
            held_ok += held["hard_err_uT"] <= target_ut
    print(
        f"[{label}] hard-iron gaps limit for offsets within {target_ut:g} µT: {largest_safe_gaps(usable, target_ut):g} % on "
        f"{len(usable)} captures; leave-one-out limits {min(limits):g}–{max(limits):g} %, held-out captures accepted "
        f"{held_in}, of them within {target_ut:g} µT: {held_ok}"
    )


if __name__ == "__main__":
    main()
