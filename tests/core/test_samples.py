"""Sample blocks: shapes, masks, concatenation, time slicing and SI conversion."""

import numpy as np
import pytest

from imuscope.core.samples import GRAVITY_MPS2, SampleBlock


def block(n=10, t0=0.0, with_truth=False):
    t = t0 + 0.004 * np.arange(1, n + 1)
    mag = np.ones((n, 3)) * 0.3
    mag[2] = np.nan
    kwargs = {}
    if with_truth:
        kwargs = dict(
            true_quat=np.tile([1.0, 0, 0, 0], (n, 1)),
            true_pos_m=np.zeros((n, 3)),
            moving=np.zeros(n, bool),
        )
    return SampleBlock(
        time_s=t,
        acc_g=np.tile([0, 0, 1.0], (n, 1)),
        gyro_dps=np.zeros((n, 3)),
        mag_gauss=mag,
        **kwargs,
    )


def test_missing_values_are_invalid_and_groups_default_to_missing():
    b = block()
    assert not b.mag_valid[2] and b.mag_valid[3]
    six_axis = SampleBlock(time_s=[0.1, 0.2], acc_g=np.zeros((2, 3)), gyro_dps=np.zeros((2, 3)))
    assert not six_axis.has_sensor("mag") and np.all(np.isnan(six_axis.mag_gauss))


def test_shape_errors_are_reported():
    with pytest.raises(ValueError, match="acc_g must have shape"):
        SampleBlock(time_s=[0.0, 1.0], acc_g=np.zeros((3, 3)))


def test_concat_and_slice_time():
    a, b = block(10), block(5, t0=0.04)
    joined = SampleBlock.concat([a, SampleBlock.empty(), b])
    assert len(joined) == 15
    np.testing.assert_array_equal(joined.time_s[10:], b.time_s)
    part = joined.slice_time(0.008, 0.02)
    np.testing.assert_allclose(part.time_s, [0.008, 0.012, 0.016])
    assert len(part.mag_valid) == 3


def test_truth_survives_only_when_every_block_has_it():
    assert SampleBlock.concat([block(3, with_truth=True), block(3, with_truth=True)]).has_truth
    assert not SampleBlock.concat([block(3, with_truth=True), block(3)]).has_truth


def test_si_conversion_round_trip():
    b = block()
    np.testing.assert_allclose(b.acc_mps2()[0], [0, 0, GRAVITY_MPS2])
    back = SampleBlock.from_si(b.time_s, b.acc_mps2(), b.gyro_radps(), b.mag_microtesla())
    np.testing.assert_allclose(back.acc_g, b.acc_g)
    np.testing.assert_allclose(back.mag_gauss[3], [0.3, 0.3, 0.3])
    assert not back.mag_valid[2]
