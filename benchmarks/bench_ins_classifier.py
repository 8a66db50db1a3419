"""The ``auto`` preset's mounting classifier on every shared recording: confusion table, leave-one-out.

    .venv/bin/python benchmarks/bench_ins_classifier.py

Recordings and what they are (from their datasets' descriptions, never from the classifier):
BROAD's 14 trials (a board moved by hand, each starting and ending at rest: hand-held with
rests), the x-io Fusion example (hand-held, mostly on a desk), the VQF recording (rest, motion,
rest), x-io's foot-mounted walk, PyShoe's 12 foot-mounted trials (walking, running, stairs). Cut
from them, so that every kind is there: BROAD 10's motion phase alone (2 min of hand-held motion,
no rest: the kind "rigid/vehicle, no rests", which the classifier names from the missing rests),
BROAD 14's first rest alone (still), the simulator's ``rest`` scenario (still), 1.5 s of a PyShoe
walk (too short).

The foot rule's two constants (``FOOT_STANCE_S``: the stance a swing must end in, s;
``FOOT_STANCE_SHARE``: the share of swings that must) are chosen by leave-one-out: for each
recording, the pair that misclassifies fewest of the others (ties: the middle of the tied pairs, the lower of two),
scored on the one left out. Printed: the features, the confusion table of the defaults
(imuscope.core.ins.auto) and of the leave-one-out choices, and the run time.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_orientation_broad import broad_dir, load_trial, shared_data

KINDS = (
    "foot-mounted walk",
    "hand-held with rests",
    "rigid/vehicle, no rests",
    "still",
    "too short",
)
STANCE_GRID_S = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.15)
SHARE_GRID = tuple(np.round(np.arange(0.05, 0.96, 0.05), 2))


def recordings() -> list[tuple[str, object, str]]:
    """(name, SampleBlock, true kind) of every shared recording found, and the cuts."""
    from pyshoe_trials import pyshoe_trials

    from imuscope.core.logs import read_log
    from imuscope.core.simulator import Simulator

    found = []
    for path in sorted(broad_dir().glob("*.mat")):
        trial = load_trial(path)
        found.append((f"BROAD {path.stem[:2]}", trial["block"], "hand-held with rests"))
        moving = trial["movement"]
        edges = np.flatnonzero(np.diff(np.r_[0, moving.astype(int), 0]))
        if path.stem.startswith("10"):
            a, b = edges[0], edges[1]
            found.append(
                (
                    "BROAD 10 motion only",
                    trial["block"].take(np.arange(a + 300, b - 300)),
                    "rigid/vehicle, no rests",
                )
            )
        if path.stem.startswith("14"):
            found.append(
                ("BROAD 14 first rest", trial["block"].take(np.arange(0, edges[0] - 300)), "still")
            )
    for name, rel, kind in (
        ("x-io fusion", "xio-fusion/sensor_data.csv", "hand-held with rests"),
        ("VQF", "vqf/imu_data.npz", "hand-held with rests"),
        ("x-io walk", "xio-gait/short_walk.csv", "foot-mounted walk"),
    ):
        if (shared_data() / rel).exists():
            found.append((name, read_log(shared_data() / rel), kind))
    trials = pyshoe_trials()
    for trial in trials:
        found.append((f"PyShoe {trial.name[5:]}", trial.block, "foot-mounted walk"))
    if trials:
        first = trials[0].block
        found.append(
            (
                "PyShoe 1.5 s",
                first.take(np.flatnonzero(first.time_s - first.time_s[0] < 1.5)),
                "too short",
            )
        )
    found.append(("simulated rest", Simulator("rest", seed=3).generate(0, 30), "still"))
    return found


def features(block) -> dict:
    """What the classifier sees: its kind with the foot rule off, and the swing counts."""
    from imuscope.core.fusion.inputs import InputState, nominal_interval_s
    from imuscope.core.motion.gait import find_strides
    from imuscope.core.ins import auto

    interval = nominal_interval_s(block.time_s)
    inputs = InputState(interval).prepare(block, gyro_offsets_dps=None, need_mag=False)
    kept = auto.MIN_FOOT_SWINGS
    try:
        auto.MIN_FOOT_SWINGS = 10**9  # the kind it would be if the swings never made it a foot
        other = auto.classify(block, inputs)
    finally:
        auto.MIN_FOOT_SWINGS = kept
    chosen = auto.classify(block, inputs)
    if other["kind"] == "too short":
        return {"other": "too short", "walk": False, "swings": 0, "planted": {}, "chosen": chosen}
    strides = find_strides(inputs.time_s, inputs.acc_g, inputs.gyro_dps, interval)
    swings = auto.foot_swings(inputs.time_s, inputs.acc_g, inputs.gyro_dps, interval)
    planted = {
        s: auto.foot_swings(inputs.time_s, inputs.acc_g, inputs.gyro_dps, interval, s)
        if swings
        else 0
        for s in STANCE_GRID_S
    }
    return {
        "other": other["kind"],
        "walk": bool(strides.is_walk or strides.is_gait),
        "swings": swings,
        "planted": planted,
        "chosen": chosen,
    }


def kind_with(feature: dict, stance_s: float, share: float) -> str:
    from imuscope.core.ins.auto import MIN_FOOT_SWINGS

    if feature["other"] == "too short":
        return "too short"
    if feature["walk"]:
        return "foot-mounted walk"
    swings = feature["swings"]
    if swings >= MIN_FOOT_SWINGS and feature["planted"][stance_s] >= share * swings:
        return "foot-mounted walk"
    return feature["other"] if feature["other"] != "foot-mounted walk" else "hand-held with rests"


def confusion(truths, predictions) -> list[str]:
    short = {
        "foot-mounted walk": "foot",
        "hand-held with rests": "hand+rests",
        "rigid/vehicle, no rests": "no rests",
        "still": "still",
        "too short": "too short",
    }
    lines = [f"{'true → classified':<20}" + "".join(f"{short[k]:>12}" for k in KINDS)]
    for truth in KINDS:
        counts = [
            sum(1 for t, p in zip(truths, predictions) if t == truth and p == k) for k in KINDS
        ]
        lines.append(f"{short[truth]:<20}" + "".join(f"{c:>12}" for c in counts))
    right = sum(t == p for t, p in zip(truths, predictions))
    lines.append(f"correct: {right} of {len(truths)}")
    return lines


def main() -> int:
    from imuscope.core.ins.auto import FOOT_STANCE_S, FOOT_STANCE_SHARE

    started = time.perf_counter()
    found = recordings()
    if not found:
        print("(skipped: no shared recordings)")
        return 0
    print(
        f"{'recording':<22}{'truth':<25}{'auto (defaults)':<25}{'swings':>7}  planted swings at stance ≥ "
        + "/".join(f"{s:g}" for s in STANCE_GRID_S)
        + " s"
    )
    feats, truths = [], []
    for name, block, truth in found:
        feature = features(block)
        feats.append(feature)
        truths.append(truth)
        planted = "/".join(str(feature["planted"].get(s, 0)) for s in STANCE_GRID_S)
        print(
            f"{name:<22}{truth:<25}{feature['chosen']['kind']:<25}{feature['swings']:>7}  {planted}",
            flush=True,
        )
    print()
    print(
        f"1. the defaults (FOOT_STANCE_S = {FOOT_STANCE_S:g} s, FOOT_STANCE_SHARE = {FOOT_STANCE_SHARE:g}): "
        "auto's own classification"
    )
    print("\n".join(confusion(truths, [f["chosen"]["kind"] for f in feats])))
    pairs = [(s, f) for s in STANCE_GRID_S for f in SHARE_GRID]
    wrong = np.array(
        [[kind_with(feat, s, f) != truth for feat, truth in zip(feats, truths)] for s, f in pairs]
    )
    print()
    print("2. leave-one-out: the pair chosen without each recording, scored on it")
    held_out = []
    for i, (name, _, truth) in enumerate(found):
        errors = wrong[:, [j for j in range(len(found)) if j != i]].sum(axis=1)
        tied = np.flatnonzero(errors == errors.min())
        s, f = pairs[tied[(len(tied) - 1) // 2]]
        predicted = kind_with(feats[i], s, f)
        held_out.append(predicted)
        if predicted != truth:
            print(f"  {name}: chosen stance ≥ {s:g} s, share {f:g} → {predicted} (truth {truth})")
    print("\n".join(confusion(truths, held_out)))
    errors = wrong.sum(axis=1)
    tied = np.flatnonzero(errors == errors.min())
    s, f = pairs[tied[(len(tied) - 1) // 2]]
    print(
        f"all recordings: fewest errors {errors.min()} with {len(tied)} pairs, their middle: stance ≥ {s:g} s, share {f:g}"
    )
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
