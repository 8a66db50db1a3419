"""The ``fusion`` engine's fast loop gives exactly what a plain loop over imufusion gives.

The engine feeds imufusion float32 rows, iterates instead of indexing and collects its outputs as
raw bytes (``core/fusion/imufusion_engine.py``: 2× faster). The oracle here is the plain way to use
the library, written out sample by sample as x-io's advanced example does: float64 rows indexed
one at a time, ``Bias.update`` → ``Ahrs.update`` (6D without a compass reading), then
``get_quaternion``, ``get_offset`` and ``get_internal_states``. Every output must be equal bit for
bit: attitude, gyro offset and both rejection flags, on logs with compass gaps, bridged gyro and
accelerometer samples, repeated timestamps (Δt = 0), jittered intervals, fed whole or in blocks,
with defaults and with the offset or the rejections changed.
"""

from __future__ import annotations

import imufusion
import numpy as np
import pytest

from imuscope.core.fusion import get_engine
from imuscope.core.fusion.imufusion_engine import ImufusionEngine, make_ahrs_and_bias
from imuscope.core.fusion.inputs import InputState, nominal_interval_s
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import Simulator
from tests.support.data import need


def plain_loop(block: SampleBlock, **params) -> dict:
    """imufusion driven the obvious way, with the settings the engine gives it."""
    nominal_dt_s = nominal_interval_s(block.time_s)
    # the same AhrsSettings / BiasSettings as the engine (not what is tested here)
    ahrs, offset = make_ahrs_and_bias(ImufusionEngine(**params).params, 1.0 / nominal_dt_s)
    inputs = InputState(nominal_dt_s).prepare(block)
    n = len(inputs)
    quat, bias = np.empty((n, 4)), np.empty((n, 3))
    acc_rejected, mag_disturbed = np.zeros(n, bool), np.zeros(n, bool)
    last, disturbed = np.array([1.0, 0.0, 0.0, 0.0]), False
    for i in range(n):
        if inputs.dt_s[i] > 0.0:
            ahrs.set_sample_period(inputs.dt_s[i])
            gyro = offset.update(inputs.gyro_dps[i])
            if inputs.mag_ok[i]:
                ahrs.update(gyro, inputs.acc_g[i], inputs.mag_gauss[i])
                disturbed = ahrs.get_internal_states().magnetometer_ignored
            else:
                ahrs.update_no_magnetometer(gyro, inputs.acc_g[i])
            acc_rejected[i] = ahrs.get_internal_states().accelerometer_ignored
            last = ahrs.get_quaternion()
        quat[i], bias[i], mag_disturbed[i] = last, offset.get_offset(), disturbed
    return {
        "quat": quat,
        "gyro_bias_dps": bias,
        "acc_rejected": acc_rejected,
        "mag_disturbed": mag_disturbed,
    }


def assert_same(out, expected: dict):
    for key, value in expected.items():
        got = out.quat if key == "quat" else out.diagnostics[key]
        assert got.dtype == value.dtype and np.array_equal(got, value), key


@pytest.fixture(scope="module")
def rough_walk() -> SampleBlock:
    """Simulated motion with everything the loop branches on: a magnet (rejections), compass
    gaps, NaN gyro and accelerometer rows, repeated timestamps and a jittered clock."""
    block = Simulator("mixed", seed=3, sample_interval_ms=4).generate(0, 30)
    t = block.time_s.copy()
    t[500:503] = t[499]  # three repeated timestamps
    t[1500:] += np.random.default_rng(0).uniform(-4e-4, 4e-4, len(t) - 1500)  # jitter
    t = np.maximum.accumulate(t)
    gyro, acc, mag = block.gyro_dps.copy(), block.acc_g.copy(), block.mag_gauss.copy()
    mag[(t > 8) & (t < 14)] += [0.5, -0.2, 0.3]
    mag[2000:2300] = np.nan
    gyro[3000:3004] = np.nan
    acc[3500:3502] = np.nan
    acc[4000:4400] *= 1.6  # shaken: the accelerometer is rejected
    return SampleBlock(time_s=t, acc_g=acc, gyro_dps=gyro, mag_gauss=mag)


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"bias_threshold_dps": 0.0},
        {"bias_period_s": 0.5, "bias_threshold_dps": 20.0},
        {"acceleration_rejection_deg": 0.0, "magnetic_rejection_deg": 0.0},
        {"rejection_timeout_s": 0.5},
    ],
    ids=str,
)
def test_fast_loop_is_the_plain_loop_bit_for_bit(rough_walk, params):
    expected = plain_loop(rough_walk, **params)
    # the cases exercise every branch: offsets learnt (unless off), both rejections, Δt = 0
    assert expected["acc_rejected"].any() == bool(params.get("acceleration_rejection_deg", 1.0))
    if params.get("bias_threshold_dps") == 0.0:
        assert not expected["gyro_bias_dps"].any()
    else:
        assert expected["gyro_bias_dps"].any()
    assert_same(get_engine("fusion", **params).process(rough_walk), expected)


def test_fast_loop_fed_in_blocks_is_the_plain_loop(rough_walk):
    engine = get_engine("fusion")
    cuts = [0, 1, 2, 499, 501, 2100, 3001, 5000, len(rough_walk)]
    from imuscope.core.fusion import EngineOutput

    out = EngineOutput.concat(
        [engine.update(rough_walk[a:b]) for a, b in zip(cuts[:-1], cuts[1:])] + [engine.finish()]
    )
    assert_same(out, plain_loop(rough_walk))


def test_fast_loop_on_the_x_io_walk_with_its_repeated_timestamps():
    from imuscope.core.logs import read_log

    walk = read_log(need("xio-gait/short_walk.csv"))
    assert (np.diff(walk.time_s) == 0).any()
    assert_same(get_engine("fusion").process(walk), plain_loop(walk))


def test_library_rounds_float64_input_as_numpy_does():
    # why casting once per block is exact: imufusion turns an f64 row into f32 with numpy's own
    # rounding, so the f32 row the engine passes is the very value it would have used
    rng = np.random.default_rng(1)
    rows = rng.normal(0, 1, (2000, 3)) * 10.0 ** rng.integers(-30, 30, (2000, 1))
    for row in rows:
        from_f64, from_f32 = imufusion.Bias(), imufusion.Bias()
        assert np.array_equal(from_f64.update(row), from_f32.update(row.astype(np.float32)))
