"""Orientation accuracy on BROAD (../shared/data/broad), scored exactly as its README defines.

    .venv/bin/python benchmarks/bench_orientation_broad.py [--skip-ahrs] [--jobs 2] [--json OUT]

Per trial and engine: error quaternion in the global frame e = q_est ⊗ q_ref⁻¹; total error
2·acos|e_w|, heading 2·atan(|e_z/e_w|), inclination 2·acos(√(e_w² + e_z²)); RMSE over samples with
movement == 1 and a finite reference, in degrees; a group's score is the mean of its trials' RMSEs.

Measured in the same run: imuscope's engines (``tuned`` = default online, ``smooth`` = default
offline, ``seed`` = the report's method, plain and with a gyro calibration taken from each
trial's first 2 s of rest, ``seed-compass``), and the peers with default parameters: ``vqf``
online and offline straight from the ``vqf`` package (``VQF.updateBatch``, ``offlineVQF``; columns vqf.online, vqf.offline),
``imufusion`` (x-io Fusion, through imuscope's ``fusion`` engine, which only sets ENU and real Δt)
and ``ahrs`` Madgwick (ahrs.madgwick) with the benchmark's tuned β = 0.12 (its output is sensor→NWU; turned into
ENU by a +90° yaw).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from imuscope.core.frames import quat_from_axis_angle, quat_multiply  # noqa: E402
from imuscope.core.samples import SampleBlock  # noqa: E402
from imuscope.core.analysis.truth import attitude_errors_deg, rmse  # noqa: E402


def shared_data() -> Path:
    env = os.environ.get("IMUSCOPE_SHARED_DATA")
    return Path(env) if env else ROOT.parent / "shared" / "data"


def broad_dir() -> Path:
    return shared_data() / "broad"


def load_trial(path: Path) -> dict:
    import scipy.io

    d = scipy.io.loadmat(path)
    rate = float(np.asarray(d["sampling_rate"]).squeeze())
    gyr = np.ascontiguousarray(d["imu_gyr"], dtype=float)
    acc = np.ascontiguousarray(d["imu_acc"], dtype=float)
    mag = np.ascontiguousarray(d["imu_mag"], dtype=float)
    n = len(gyr)
    return {
        "name": path.stem,
        "rate_hz": rate,
        "gyr": gyr,
        "acc": acc,
        "mag": mag,
        "opt_quat": np.asarray(d["opt_quat"], dtype=float),
        "opt_pos": np.asarray(d["opt_pos"], dtype=float),
        "movement": np.asarray(d["movement"]).reshape(-1).astype(bool),
        "block": SampleBlock.from_si(np.arange(n) / rate, acc, gyr, mag),
    }


def score(q_est: np.ndarray, q_ref: np.ndarray, movement: np.ndarray) -> dict:
    """BROAD's errors (degrees): RMSE of total, heading and inclination over movement == 1."""
    errors = attitude_errors_deg(q_est, q_ref)  # NaN where the reference is hidden
    return {name: rmse(values, movement) for name, values in errors.items()}


def rest_gyro_calibration(trial: dict, seconds: float = 2.0) -> dict:
    """Gyro offsets (°/s) from the trial's first seconds of rest, as the report's set-up does."""
    n = int(seconds * trial["rate_hz"])
    return {"gyro_offsets_dps": np.rad2deg(trial["gyr"][:n].mean(axis=0)).tolist()}


def run_method(method: str, trial: dict) -> np.ndarray:
    """Attitudes (N, 4) sensor→ENU of one method on one trial."""
    ts = 1.0 / trial["rate_hz"]
    if method == "vqf.online":
        from vqf import VQF

        return VQF(ts).updateBatch(trial["gyr"], trial["acc"], trial["mag"])["quat9D"]
    if method == "vqf.offline":
        from vqf import offlineVQF

        return offlineVQF(trial["gyr"], trial["acc"], trial["mag"], ts)["quat9D"]
    if method == "ahrs.madgwick":
        from ahrs.filters import Madgwick

        q = Madgwick(
            gyr=trial["gyr"],
            acc=trial["acc"],
            mag=trial["mag"],
            frequency=trial["rate_hz"],
            beta=0.12,
        ).Q
        return quat_multiply(
            quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.pi / 2), q
        )  # NWU → ENU
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.fusion import ENGINES

    profile = None
    engine = method
    if method == "seed+cal":
        engine, profile = "seed", rest_gyro_calibration(trial)
    if method == "imufusion":
        engine = "fusion"
    return process_block(
        trial["block"],
        engine=engine,
        profile=profile,
        zupt=False,
        offline=not ENGINES[engine].causal,
    ).quat


OURS = ["tuned", "smooth", "seed", "seed+cal", "seed-compass"]
PEERS = ["vqf.online", "vqf.offline", "imufusion", "ahrs.madgwick"]


def _score_trial(args):
    path, methods = args
    trial = load_trial(Path(path))
    out = {}
    for method in methods:
        start = time.process_time()
        q = run_method(method, trial)
        out[method] = {
            **score(q, trial["opt_quat"], trial["movement"]),
            "cpu_s": time.process_time() - start,
        }
    return trial["name"], out


def group_table(per_trial: dict, groups: dict, methods: list, metric: str = "total") -> list[str]:
    lines = [f"{'group':<20}{'n':>3}" + "".join(f"{m[:12]:>13}" for m in methods)]
    names = sorted(per_trial)
    for group in groups:
        members = [t for t in names if group in groups_of(t, groups)]
        if not members:
            continue
        row = f"{group:<20}{len(members):>3}"
        for m in methods:
            row += f"{np.mean([per_trial[t][m][metric] for t in members]):>13.2f}"
        lines.append(row)
    return lines


_TRIAL_GROUPS: dict = {}


def groups_of(trial: str, groups) -> list:
    return _TRIAL_GROUPS.get(trial, [])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skip-ahrs",
        action="store_true",
        help="leave out ahrs Madgwick (pure Python, ~20 s per trial)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument(
        "--trials", default=None, help="comma-separated trial number prefixes, e.g. 02,14"
    )
    parser.add_argument("--json", default=None, help="also write all figures to this JSON file")
    args = parser.parse_args(argv)
    folder = broad_dir()
    if not folder.exists():
        print(f"BROAD data not found at {folder} (set IMUSCOPE_SHARED_DATA)", file=sys.stderr)
        return 2
    meta = json.loads((folder / "trials.json").read_text())
    paths = sorted(folder.glob("*.mat"))
    if args.trials:
        wanted = tuple(args.trials.split(","))
        paths = [p for p in paths if p.name.startswith(wanted)]
    methods = OURS + [p for p in PEERS if not (args.skip_ahrs and p.startswith("ahrs"))]
    for p in paths:
        _TRIAL_GROUPS[p.stem] = meta["trials"][p.stem]["groups"]
    group_names = [g["name"] for g in meta["groups"]]
    started = time.perf_counter()
    jobs = [(str(p), methods) for p in paths]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            results = dict(pool.map(_score_trial, jobs))
    else:
        results = dict(map(_score_trial, jobs))
    print(f"BROAD: {len(paths)} trials, {time.perf_counter() - started:.0f} s wall\n")
    print("Per trial, total RMSE (°):")
    print(f"{'trial':<42}" + "".join(f"{m[:12]:>13}" for m in methods))
    for name in sorted(results):
        print(f"{name:<42}" + "".join(f"{results[name][m]['total']:>13.2f}" for m in methods))
    for metric in ("total", "heading", "inclination"):
        print(f"\nMean {metric} RMSE per group (°):")
        print("\n".join(group_table(results, group_names, methods, metric)))
    means = {m: np.mean([results[t][m]["total"] for t in results]) for m in methods}
    print(
        "\nTargets: default online (tuned) %.2f° vs VQF online %.2f° (%s); offline (smooth) %.2f° vs 0.9 × offline VQF %.2f° (%s)"
        % (
            means["tuned"],
            means["vqf.online"],
            "met" if means["tuned"] <= means["vqf.online"] else "NOT met",
            means["smooth"],
            0.9 * means["vqf.offline"],
            "met" if means["smooth"] <= 0.9 * means["vqf.offline"] else "NOT met",
        )
    )
    if args.json:
        Path(args.json).write_text(
            json.dumps({"per_trial": results, "means_total": means}, indent=1)
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
