"""The ``auto`` preset's classifier (batch and streaming), the INS on logs it must not trust (too
short, gaps, silences), and the hand-held-with-rests navigation's uncertainty, phase by phase.

The simulator stands in for a device; shared recordings are used where they are found.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import Simulator
from tests.support.data import shared_data


def _rest_then_walk(rest_s=20.0, walk_s=40.0) -> SampleBlock:
    rest = Simulator("rest", seed=2).generate(0.0, rest_s)
    walk = Simulator("walk", seed=2).generate(0.0, walk_s)
    walk = dataclasses.replace(
        walk, time_s=walk.time_s + rest.time_s[-1] + (walk.time_s[1] - walk.time_s[0])
    )
    return SampleBlock.concat([rest, walk])


def _blocks(block: SampleBlock, seconds: float):
    edges = np.searchsorted(
        block.time_s, np.arange(block.time_s[0], block.time_s[-1] + seconds, seconds)
    )
    for a, b in zip(edges[:-1], edges[1:]):
        if b > a:
            yield block.take(np.arange(a, b))


def broad_trial(name: str):
    """A shared BROAD trial: its MATLAB variables and its samples as a block (skips without it)."""
    path = shared_data() / "broad" / name
    if not path.exists():
        pytest.skip(f"shared data file {path} not found (set IMUSCOPE_SHARED_DATA)")
    import scipy.io

    mat = scipy.io.loadmat(path)
    rate = float(np.asarray(mat["sampling_rate"]).squeeze())
    n = len(mat["imu_gyr"])
    block = SampleBlock.from_si(np.arange(n) / rate, mat["imu_acc"], mat["imu_gyr"], mat["imu_mag"])
    return mat, block


def test_streaming_classifier_waits_decides_and_changes_its_mind_once():
    from imuscope.core.ins.live_mounting import UNDECIDED, MountingClassifier

    classifier = MountingClassifier()
    decisions = [classifier.feed(part) for part in _blocks(_rest_then_walk(), 0.25)]
    early = [d for d in decisions if d.seen_s < 1.5]
    assert early and all(d.kind == UNDECIDED and not d.changed for d in early)  # not enough seen
    changes = [d for d in decisions if d.changed]
    assert [d.kind for d in changes] == ["still", "foot-mounted walk"]  # decided, then one change
    still, walk = changes
    assert still.seen_s < 5.0 and "rest" in still.reason
    assert 20.0 < walk.seen_s < 35.0  # after the walk began, once it had seen enough strides
    assert (
        "changed its mind" in walk.reason
        and "was still" in walk.reason
        and ("strides" in walk.reason or "swings" in walk.reason)
    )
    assert decisions[-1].kind == "foot-mounted walk" and not decisions[-1].changed


def test_streaming_classifier_agrees_with_the_whole_log():
    from imuscope.core.fusion.inputs import InputState, nominal_interval_s
    from imuscope.core.ins.auto import classify
    from imuscope.core.ins.live_mounting import MountingClassifier

    for scenario in ("figure8", "walk", "rest"):
        block = Simulator(scenario, seed=5).generate(0.0, 30.0)
        inputs = InputState(nominal_interval_s(block.time_s)).prepare(
            block, gyro_offsets_dps=None, need_mag=False
        )
        whole = classify(block, inputs)["kind"]
        classifier = MountingClassifier()
        for part in _blocks(block, 0.5):
            last = classifier.feed(part)
        assert last.kind == whole, scenario


def test_broad_16_fast_hand_held_shaking_is_not_a_foot():
    from imuscope.core.fusion.inputs import InputState, nominal_interval_s
    from imuscope.core.ins.auto import classify

    mat, block = broad_trial("16_undisturbed_fast_translation_B.mat")
    inputs = InputState(nominal_interval_s(block.time_s)).prepare(
        block, gyro_offsets_dps=None, need_mag=False
    )
    found = classify(block, inputs)
    assert found["kind"] == "hand-held with rests"
    assert "swings, but only" in found["reason"]  # it says why the swings did not make it a foot


def _with_missing_gyro(block: SampleBlock, rows) -> SampleBlock:
    valid = block.gyro_valid.copy() if block.gyro_valid is not None else np.ones(len(block), bool)
    gyro = block.gyro_dps.copy()
    valid[rows] = False
    gyro[rows] = np.nan
    return dataclasses.replace(block, gyro_dps=gyro, gyro_valid=valid)


def test_a_stretch_of_missing_readings_gets_the_fallback_and_says_where():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    block = Simulator("walk", seed=4).generate(0.0, 20.0)
    gap = np.flatnonzero(
        (block.time_s >= 10.0) & (block.time_s < 10.3)
    )  # 0.3 s of lost gyro readings
    engine = get_engine("ins", offline=True)
    results = process_block(_with_missing_gyro(block, gap), engine=engine, offline=True)
    assert engine.choice["fallback"] and engine.choice["kind"] == "gaps"
    warning = engine.choice_summary()["warnings"][0]
    assert (
        "gaps in the readings" in warning and "10.0" in warning and f"{len(gap)} samples" in warning
    )
    assert "pos_sd_m" not in results.diagnostics and len(results) == len(block)


def test_a_few_missing_readings_keep_the_ins_with_a_warning():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    block = Simulator("walk", seed=4).generate(0.0, 20.0)
    engine = get_engine("ins", offline=True)
    results = process_block(_with_missing_gyro(block, [1200, 3400]), engine=engine, offline=True)
    assert engine.choice["fallback"] is None and engine.choice["kind"] == "foot-mounted walk"
    assert any("2 samples" in w for w in engine.choice_summary()["warnings"])
    assert "pos_sd_m" in results.diagnostics


def test_a_silence_restarts_the_ins_and_names_the_time():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    block = Simulator("walk", seed=4).generate(0.0, 30.0)
    kept = np.flatnonzero(
        (block.time_s < 12.0) | (block.time_s >= 14.0)
    )  # 2 s with no samples at all
    engine = get_engine("ins", offline=True)
    process_block(block.take(kept), engine=engine, offline=True)
    warnings = engine.choice_summary()["warnings"]
    assert "1 silence(s)" in warnings[0] and "14.0" in warnings[0]


def _two_motion_phases() -> tuple[
    SampleBlock, list[tuple[float, float]], list[tuple[float, float]]
]:
    """Two simulated hand-held figure-eights of 20 s, each between rests of 2 s: the block, the
    motion phases and the rests (s, from the simulator's truth)."""
    first = Simulator("figure8", seed=7).generate(0.0, 24.0)
    second = Simulator("figure8", seed=8).generate(0.0, 24.0)
    second = dataclasses.replace(second, time_s=second.time_s + 24.0)
    block = SampleBlock.concat([first, second])
    moving = np.r_[first.moving, second.moving]
    edges = np.flatnonzero(np.diff(np.r_[0, moving.astype(int), 0]))
    phases = [(block.time_s[a], block.time_s[b - 1]) for a, b in zip(edges[0::2], edges[1::2])]
    rests = [(0.0, phases[0][0]), (phases[0][1], phases[1][0]), (phases[1][1], block.time_s[-1])]
    return block, phases, rests


def test_hand_held_uncertainty_grows_in_motion_and_the_rests_bound_it():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    block, phases, rests = _two_motion_phases()
    engine = get_engine(
        "ins:hand_reach_m=0", offline=True
    )  # the inertial part alone (the prior: below)
    results = process_block(block, engine=engine, offline=True)
    assert (
        engine.choice["kind"] == "hand-held with rests"
        and engine.choice["navigation"] == "rest-bounded"
    )
    pos_sd = results.diagnostics["pos_sd_m"][:, 0]
    vel_sd = engine.rest_bounded_run.vel_sd
    t = block.time_s
    inside = lambda lo, hi, margin=0.4: (t >= lo + margin) & (t <= hi - margin)
    for (
        lo,
        hi,
    ) in phases:  # the position's uncertainty grows through each motion phase, by 10 cm or more
        start, end = pos_sd[np.searchsorted(t, lo)], pos_sd[np.searchsorted(t, hi)]
        assert end - start > 0.1
        assert np.all(np.diff(pos_sd[inside(lo, hi, 0.0)]) > -1e-6)  # and never shrinks there
    assert pos_sd[np.searchsorted(t, phases[0][1])] > 10 * pos_sd[np.searchsorted(t, phases[0][0])]
    for lo, hi in rests:  # and holds at each rest: a rest observes the velocity, not the position
        held = pos_sd[inside(lo, hi)]
        assert np.ptp(held) < max(0.02 * held.max(), 0.002)  # m
    for (lo, hi), (rest_lo, rest_hi) in zip(
        phases, rests[1:]
    ):  # the velocity's collapses at the rest after
        peak = vel_sd[inside(lo, hi)].max()
        at_rest = np.median(vel_sd[inside(rest_lo, rest_hi)])
        assert peak > 0.01 and at_rest < peak / 5  # m/s
    # the first phase's end: the truth within 3σ of the estimate (the sd is not a decoration)
    end = np.searchsorted(t, rests[1][0] + 0.5)
    truth = block.true_pos_m[end] - block.true_pos_m[0]
    assert (
        np.linalg.norm(results.pos_m[end] - results.pos_m[0] - truth) < 3 * np.sqrt(3) * pos_sd[end]
    )


def test_process_json_says_what_it_took_a_hand_held_log_for_and_writes_the_uncertainty(
    tmp_path, capsys
):
    import csv
    import json

    from imuscope.app.cli import main
    from imuscope.core.logs import write_log

    block, _, _ = _two_motion_phases()
    log = tmp_path / "hand.csv"
    write_log(log, block, {"data_interval_ms": 4})
    out = tmp_path / "r.csv"
    assert main(["process", str(log), "--out", str(out), "--engine", "ins", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    mounting = summary["mounting"]
    assert mounting["kind"] == "hand-held with rests" and mounting["navigation"] == "rest-bounded"
    assert "rests of ≥ 0.3 s" in mounting["reason"] and summary["zupt_preset"] == "hand"
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(row for row in handle if not row.startswith("#")))
    sd = np.array([float(row["pos_sd_e_m"]) for row in rows])
    assert sd[-1] > 10 * sd[0] and len(rows) == len(block)


def test_rest_drift_with_the_ins_stays_below_a_millimetre_a_second():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    sim = Simulator("rest", seed=0, sample_interval_ms=4)
    block = sim.generate(0.0, 30.0)
    profile = {"gyro_offsets_dps": sim.errors.gyro_bias_dps.tolist()}
    engine = get_engine("ins", profile=profile, offline=True)
    results = process_block(block, engine=engine, offline=True, profile=profile)
    assert engine.choice["kind"] == "still"
    per_second = results.pos_m[::250]
    assert np.linalg.norm(np.diff(per_second, axis=0), axis=1).max() <= 0.001  # m per s: 0.1 cm/s
    # and the hand-held path holds still at its rests too
    block, _, rests = _two_motion_phases()
    engine = get_engine("ins", offline=True)
    results = process_block(block, engine=engine, offline=True)
    for lo, hi in rests:
        inside = np.flatnonzero((block.time_s >= lo + 0.4) & (block.time_s <= hi - 0.4))
        moved = np.linalg.norm(results.pos_m[inside[-1]] - results.pos_m[inside[0]])
        assert moved <= 0.001 * (block.time_s[inside[-1]] - block.time_s[inside[0]])


def test_broad_14_phase_by_phase_the_uncertainty_grows_in_motion_and_the_velocity_collapses_at_rest():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    mat, block = broad_trial("14_undisturbed_slow_translation_with_breaks_B.mat")
    moving = np.asarray(mat["movement"]).ravel().astype(bool)  # the dataset's own phases
    engine = get_engine("ins", offline=True)
    results = process_block(block, engine=engine, offline=True)
    assert engine.choice["kind"] == "hand-held with rests"
    pos_sd = results.diagnostics["pos_sd_m"][:, 0]
    vel_sd = engine.rest_bounded_run.vel_sd
    edges = np.flatnonzero(np.diff(np.r_[0, moving.astype(int), 0]))
    margin = int(2 * float(np.asarray(mat["sampling_rate"]).squeeze()))  # 2 s
    for a, b in zip(edges[0::2], edges[1::2]):
        assert (
            pos_sd[b - 1] - pos_sd[a] > 0.01
        )  # m: grows through the phase (the workspace prior bounds it)
        after = slice(b + margin, b + 3 * margin)  # the rest after it
        assert np.ptp(pos_sd[after]) < 0.002 and vel_sd[after].max() < vel_sd[a:b].max() / 5
    assert pos_sd.max() < 0.3  # m: never beyond the workspace prior's reach
    assert np.mean(results.stationary[~moving]) > 0.9 and np.mean(results.stationary[moving]) < 0.05


def _phases_and_rests(motion_s=25.0, rest_s=5.0, count=4, rate_hz=100.0):
    """(dt (n,) s, rest (n,) bool, the motion phases as (a, b) index pairs): a rest, then
    ``count`` motion phases each followed by a rest."""
    pieces = [np.ones(int(rest_s * rate_hz), bool)]
    for _ in range(count):
        pieces += [np.zeros(int(motion_s * rate_hz), bool), np.ones(int(rest_s * rate_hz), bool)]
    rest = np.concatenate(pieces)
    dt = np.full(len(rest), 1.0 / rate_hz)
    dt[0] = 0.0
    edges = np.flatnonzero(np.diff(np.r_[0, (~rest).astype(int), 0]))
    return dt, rest, list(zip(edges[0::2], edges[1::2]))


def test_workspace_prior_holds_a_drifting_hand_held_board_within_reach_and_its_sd_bounded():
    from imuscope.core.ins.rest_bounded import navigate

    # the board never moves, but each phase's tilt error grows linearly (the gyro's drift), a
    # false acceleration the rests cannot see once the tilt is re-levelled there
    dt, rest, phases = _phases_and_rests()
    t = np.cumsum(dt)
    rng = np.random.default_rng(4)
    acc = rng.normal(0.0, 0.01, (len(dt), 3))
    for a, b in phases:
        acc[a:b] += np.outer(
            t[a:b] - t[a], rng.choice([-1.0, 1.0], 3) * 0.0005
        )  # m/s³: 0.07° in 25 s
    at_rest = np.flatnonzero(rest)
    free = navigate(acc, dt, rest)
    held = navigate(acc, dt, rest, reach_m=0.3)
    assert np.linalg.norm(free.pos[at_rest], axis=1).max() > 1.5  # m: the inertial drift alone
    assert free.pos_sd[-1] > 0.5
    assert np.abs(held.pos[at_rest]).max() < 2 * 0.3  # m, every axis: within 2σ of the prior
    assert (
        np.linalg.norm(held.pos[at_rest], axis=1).max()
        < np.linalg.norm(free.pos[at_rest], axis=1).max() / 3
    )
    assert held.pos_sd.max() < 0.3  # the prior bounds the uncertainty: never more than the reach
    assert np.all(np.isfinite(held.pos)) and held.diverged_at is None


def test_workspace_prior_keeps_a_well_measured_move_to_a_new_spot():
    from imuscope.core.ins.rest_bounded import navigate

    # a 5 s move of 0.5 m east (a smooth minimum-jerk profile), then a rest there: the prior is
    # where the board can be, not a claim that it comes back
    dt, rest, phases = _phases_and_rests(motion_s=5.0, rest_s=5.0, count=1)
    t = np.cumsum(dt)
    ((a, b),) = phases
    s = (t[a:b] - t[a]) / (t[b] - t[a])
    acc = np.zeros((len(dt), 3))
    acc[a:b, 0] = 0.5 * (60 * s - 180 * s**2 + 120 * s**3) / (t[b] - t[a]) ** 2
    acc += np.random.default_rng(5).normal(0.0, 0.01, acc.shape)
    run = navigate(acc, dt, rest, reach_m=0.3)
    assert abs(run.pos[-1, 0] - 0.5) < 0.05 and np.abs(run.pos[-1, 1:]).max() < 0.05  # m
    assert abs(run.pos[-1, 0] - 0.5) < 3 * run.pos_sd[-1]


def test_broad_trials_with_breaks_the_default_beats_the_board_never_moved():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    broad = shared_data() / "broad"
    names = (
        "05_undisturbed_slow_rotation_with_breaks_B",
        "14_undisturbed_slow_translation_with_breaks_B",
    )
    if not all((broad / f"{name}.mat").exists() for name in names):
        pytest.skip(
            f"shared BROAD trials with breaks not found in {broad} (set IMUSCOPE_SHARED_DATA)"
        )
    import scipy.io

    for name in names:
        mat = scipy.io.loadmat(broad / f"{name}.mat")
        rate = float(np.asarray(mat["sampling_rate"]).squeeze())
        n = len(mat["imu_gyr"])
        block = SampleBlock.from_si(
            np.arange(n) / rate, mat["imu_acc"], mat["imu_gyr"], mat["imu_mag"]
        )
        truth = np.asarray(mat["opt_pos"], float)
        ok = np.all(np.isfinite(truth), axis=1)
        truth = truth[ok] - truth[ok][0]
        engine = get_engine("ins", offline=True)
        est = process_block(block, engine=engine, offline=True).pos_m
        # the inertial drift exceeds the reach on BROAD: the product says the prior holds the position
        assert any("workspace prior" in w for w in engine.choice_summary()["warnings"]), name
        est = (est - est[0])[ok]
        h = est[:, :2].T @ truth[:, :2]  # the yaw that best fits (the log has no north)
        turn = np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
        c, s = np.cos(turn), np.sin(turn)
        est[:, :2] = est[:, :2] @ np.array([[c, s], [-s, c]])
        rmse = np.sqrt(np.mean(np.sum((est - truth) ** 2, axis=1)))
        never_moved = np.sqrt(np.mean(np.sum(truth**2, axis=1)))
        assert rmse < 0.8 * never_moved, name


def test_the_prior_warning_names_the_drift_and_comes_only_when_the_drift_exceeds_the_reach():
    from imuscope.core.fusion import get_engine
    from imuscope.core.motion.pipeline import process_block

    block, _, _ = _two_motion_phases()  # simulated: the inertial data alone drift 1.35 m
    warned = {}
    for reach in (0.3, 1.0):
        engine = get_engine(f"ins:hand_reach_m={reach}", offline=True)
        process_block(block, engine=engine, offline=True)
        assert engine.choice["navigation"] == "rest-bounded"
        warned[reach] = [w for w in engine.choice_summary()["warnings"] if "workspace prior" in w]
    assert (
        len(warned[0.3]) == 1 and "m from its start" in warned[0.3][0] and "0.3 m" in warned[0.3][0]
    )
    assert warned[1.0] == []  # within 2 reaches: nothing to say
