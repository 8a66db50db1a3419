"""Every engine against the simulator's ground truth; batch = streaming; state round-trip;
missing and invalid samples; conventions checked on a slice of real data (BROAD).

Bounds (RMS attitude error over 40 s, calibrated 1056 errors, seed 1): measured values are
0.2–1.0° for the VQF-based engines and seed, ~1.5° for Fusion on 'mixed'; the bounds are about
twice that, well below what a convention or sign error would give (tens of degrees).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.core.frames import quat_angle_deg
from imuscope.core.fusion import ENGINES, EngineOutput, get_engine
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import Simulator
from tests.support.data import shared_data

RMS_BOUND_DEG = {
    "tuned": 2.0,
    "smooth": 2.0,
    "vqf": 2.0,
    "vqf-offline": 2.0,
    "fusion": 3.0,
    "seed": 1.5,
}


@pytest.fixture(scope="module")
def mixed():
    sim = Simulator("mixed", seed=1, sample_interval_ms=4)
    block = sim.generate(0, 40)
    e = sim.errors
    profile = {
        "compass": {
            "offset_gauss": e.hard_iron_gauss.tolist(),
            "matrix": np.linalg.inv(e.soft_iron).tolist(),
        },
        "gyro_offsets_dps": e.gyro_bias_dps.tolist(),
    }
    return block, profile


@pytest.mark.parametrize("name", sorted(RMS_BOUND_DEG))
def test_engine_on_simulator_within_bound(name, mixed):
    from imuscope.core.motion.pipeline import process_block

    block, profile = mixed
    results = process_block(block, engine=name, profile=profile, offline=not ENGINES[name].causal)
    err = quat_angle_deg(results.quat, block.true_quat)
    assert np.sqrt(np.mean(err**2)) < RMS_BOUND_DEG[name]
    assert np.allclose(np.linalg.norm(results.quat, axis=1), 1.0, atol=1e-6)


def test_seed_compass_on_pure_rotation():
    # the compass variant trusts the accelerometer's tilt: fine only without linear acceleration
    sim = Simulator("rotate", seed=1, sample_interval_ms=4)
    block = sim.generate(0, 40)
    e = sim.errors
    profile = {
        "compass": {
            "offset_gauss": e.hard_iron_gauss.tolist(),
            "matrix": np.linalg.inv(e.soft_iron).tolist(),
        }
    }
    from imuscope.core.motion.pipeline import process_block

    err = quat_angle_deg(
        process_block(block, engine="seed-compass", profile=profile).quat, block.true_quat
    )
    assert np.sqrt(np.mean(err**2)) < 1.5


@pytest.mark.parametrize("name", sorted(ENGINES))
def test_batch_equals_blocks_with_state_round_trip(name, mixed):
    block = mixed[0][:3000]
    batch = get_engine(name).process(block)
    engine = get_engine(name)
    parts = []
    cuts = [0, 1, 250, 1000, 1001, 2222, 3000]
    for a, b in zip(cuts[:-1], cuts[1:]):
        parts.append(engine.update(block[a:b]))
        if b == 1000:
            state = json.loads(json.dumps(engine.get_state()))  # JSON-able, and enough to resume
            engine = get_engine(name)
            engine.set_state(state)
    parts.append(engine.finish())
    streamed = EngineOutput.concat(parts)
    assert len(streamed) == len(block)
    if name == "fusion":
        # imufusion exposes no internal state: after the restore its rejection timers restart;
        # the attitude continues from the saved one, so output stays within a few hundredths °
        assert quat_angle_deg(streamed.quat, batch.quat).max() < 0.05
    else:
        assert quat_angle_deg(streamed.quat, batch.quat).max() < 1e-6


@pytest.mark.parametrize("name", ["tuned", "vqf", "fusion"])
def test_blocks_without_restore_are_identical(name, mixed):
    block = mixed[0][:2000]
    batch = get_engine(name).process(block)
    engine = get_engine(name)
    streamed = EngineOutput.concat(
        [engine.update(block[i : i + 137]) for i in range(0, 2000, 137)] + [engine.finish()]
    )
    np.testing.assert_allclose(streamed.quat, batch.quat, atol=1e-12)


@pytest.mark.parametrize("name", ["tuned", "vqf", "fusion", "seed", "smooth"])
def test_missing_compass_and_nan_gyro_acc_are_bridged(name, mixed):
    from imuscope.core.calibration.apply import apply_profile

    block = apply_profile(mixed[0][:4000], mixed[1])
    gyro = block.gyro_dps.copy()
    acc = block.acc_g.copy()
    mag = block.mag_gauss.copy()
    gyro[1000:1003] = np.nan
    acc[2000:2002] = np.nan
    mag[1500:2500] = np.nan
    holed = SampleBlock(time_s=block.time_s, acc_g=acc, gyro_dps=gyro, mag_gauss=mag)
    out = get_engine(name).process(holed)
    assert np.isfinite(out.quat).all()
    assert (
        out.diagnostics["gyro_bridged"][1000:1003].all()
        and out.diagnostics["gyro_bridged"].sum() == 3
    )
    assert (
        out.diagnostics["acc_bridged"][2000:2002].all()
        and out.diagnostics["acc_bridged"].sum() == 2
    )
    clean = get_engine(name).process(block)
    diff = quat_angle_deg(out.quat, clean.quat)
    if ENGINES[name].causal:
        assert diff[:995].max() < 1e-9  # before the first hole nothing changed
    # 4 s without compass (6D updates), a 12 ms gyro hold and an 8 ms accelerometer hold cost
    # well under a degree
    assert diff.max() < 1.0


def test_six_axis_log_runs_every_engine():
    sim = Simulator("figure8", seed=2, sample_interval_ms=4)
    block = sim.generate(0, 10)
    six = SampleBlock(time_s=block.time_s, acc_g=block.acc_g, gyro_dps=block.gyro_dps)
    for name in ENGINES:
        out = get_engine(name).process(six)
        assert len(out) == len(six) and np.isfinite(out.quat).all(), name
        # no compass, so nothing can be magnetically disturbed (VQF and Fusion flagged every sample)
        assert not out.diagnostics.get("mag_disturbed", np.zeros(1, bool)).any(), name


@pytest.mark.parametrize("name", ["tuned", "vqf", "fusion", "smooth"])
def test_mag_disturbed_flags_a_magnet_and_holds_through_a_compass_gap(name, mixed):
    from imuscope.core.calibration.apply import apply_profile

    block = apply_profile(mixed[0], mixed[1])
    t, mag = block.time_s, block.mag_gauss.copy()
    mag[(t >= 20) & (t < 30)] += [0.4, 0.0, 0.3]  # a magnet near the sensor, 10 s
    gap = (t >= 23) & (t < 23.2)  # a compass dropout while it is there
    mag[gap] = np.nan
    flag = (
        get_engine(name)
        .process(SampleBlock(time_s=t, acc_g=block.acc_g, gyro_dps=block.gyro_dps, mag_gauss=mag))
        .diagnostics["mag_disturbed"]
    )
    assert flag[(t >= 20.5) & (t < 25)].mean() > 0.9  # Fusion gives up rejecting after 5 s
    assert flag[gap].all()
    assert not flag[t >= 32].any()  # the magnet is gone


def test_zero_dt_rows_add_no_rotation():
    # every timestamp twice, as in x-io's gait log; 6 s, because Fusion holds a 6D heading at
    # zero during its 3 s start-up
    t = np.repeat(np.arange(1500) * 0.004, 2)
    n = len(t)
    gyro = np.tile([0.0, 0.0, 90.0], (n, 1))
    acc = np.tile([0.0, 0.0, 1.0], (n, 1))
    block = SampleBlock(time_s=t, acc_g=acc, gyro_dps=gyro)
    for name in ("vqf", "fusion", "seed"):
        out = get_engine(name, **({"tauAcc": 1e6} if name == "vqf" else {})).process(block)
        start, stop = 2000, 2800  # 3.99 s … 5.59 s
        turned = quat_angle_deg(out.quat[stop], out.quat[start])
        # 400 real intervals of 4 ms at 90 °/s = 144°, not twice that
        expected = 90.0 * (t[stop] - t[start])
        assert turned == pytest.approx(expected, abs=3.0), name


def test_get_engine_names_and_errors():
    assert get_engine("default").name == "tuned"
    assert get_engine(None, offline=True).name == "smooth"
    with pytest.raises(ValueError, match="valid"):
        get_engine("nope")


@pytest.fixture(scope="module")
def broad_slice():
    path = shared_data() / "broad" / "02_undisturbed_slow_rotation_B.mat"
    if not path.exists():
        pytest.skip(f"BROAD data not found at {path} (set IMUSCOPE_SHARED_DATA)")
    import scipy.io

    d = scipy.io.loadmat(path)
    rate = float(np.asarray(d["sampling_rate"]).squeeze())
    n = int(60 * rate)
    block = SampleBlock.from_si(
        np.arange(n) / rate, d["imu_acc"][:n], d["imu_gyr"][:n], d["imu_mag"][:n]
    )
    return block, d["opt_quat"][:n], np.asarray(d["movement"]).reshape(-1)[:n].astype(bool)


@pytest.mark.parametrize("name", ["vqf", "fusion", "tuned"])
def test_quaternion_convention_matches_broad_reference(name, broad_slice):
    # BROAD's opt_quat is sensor→ENU, w-first: a convention slip (NWU, conjugate, x-first) shows as
    # tens of degrees; the real engines sit within a few degrees
    block, reference, moving = broad_slice
    out = get_engine(name).process(block)
    ok = (block.time_s > 5.0) & np.isfinite(reference).all(axis=1)  # after the filters settle
    err = quat_angle_deg(out.quat[ok], reference[ok])
    assert np.sqrt(np.mean(err**2)) < 4.0
