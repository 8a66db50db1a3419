"""Compass calibration on BROAD's attached-magnet and translation trials (real data)."""

from __future__ import annotations


import numpy as np
import pytest

from imuscope.core.calibration.compass import calibrate_compass
from imuscope.core.samples import SampleBlock
from tests.support.data import shared_data

DATA = shared_data()
BROAD = DATA / "broad"
TRIALS = {
    32: "32_disturbed_attached_magnet_1cm.mat",
    34: "34_disturbed_attached_magnet_3cm.mat",
    10: "10_undisturbed_slow_translation_A.mat",
    21: "21_undisturbed_fast_combined.mat",
}
# magnet-on offsets read from motion capture (data README), µT
REFERENCE_OFFSET_UT = {32: [-6.5, -1.2, 57.8], 34: [-1.5, 0.4, 13.4]}

_cache = {}


def broad_block(trial: int) -> SampleBlock:
    path = BROAD / TRIALS[trial]
    if not path.exists():
        pytest.skip(f"BROAD trial {trial} not found at {path} (set IMUSCOPE_SHARED_DATA)")
    if trial not in _cache:
        import scipy.io

        d = scipy.io.loadmat(path)
        rate = float(d["sampling_rate"][0, 0])
        n = len(d["imu_mag"])
        _cache[trial] = SampleBlock.from_si(
            np.arange(n) / rate, d["imu_acc"], d["imu_gyr"], d["imu_mag"]
        )
    return _cache[trial]


@pytest.mark.parametrize("trial", [32, 34])
def test_offset_in_the_magnet_window_matches_the_reference(trial):
    result = calibrate_compass(broad_block(trial).slice_time(50.0, 90.0))
    offset_ut = result.correction.offset_gauss * 100.0
    assert np.linalg.norm(offset_ut - REFERENCE_OFFSET_UT[trial]) < 1.5
    # the window covers only part of the sphere: not a full calibration, but its offset is good
    # enough to keep as a hard-iron one, and its stated uncertainty covers the error
    assert result.accepted and result.model == "hard-iron", result.reason
    assert 15 <= result.metrics.gaps_pct < 60
    sigma_ut = np.linalg.norm(result.offset_sigma_gauss) * 100
    assert 0 < sigma_ut < 3
    assert result.as_json()["model"] == "hard-iron" and "soft iron not fitted" in result.notes[0]


@pytest.mark.parametrize("trial", [32, 34])
def test_whole_trial_is_refused_as_mixed(trial):
    result = calibrate_compass(broad_block(trial))
    assert not result.accepted
    assert result.mixed.mixed and result.reasons[0].startswith("mixed magnetic states")
    # the two states found differ by about the magnet's offset
    assert result.mixed.offset_change_gauss * 100 == pytest.approx(
        np.linalg.norm(REFERENCE_OFFSET_UT[trial]), rel=0.15
    )


def test_translation_trial_is_refused_for_coverage():
    result = calibrate_compass(broad_block(10))
    assert not result.accepted and "coverage" in result.reason and "barely rotated" in result.reason


def test_undisturbed_combined_trial_is_accepted_and_one_state():
    result = calibrate_compass(broad_block(21))
    assert result.accepted, result.reason
    assert not result.mixed.mixed
    # BROAD's magnetometer is already calibrated by its maker: our offset is near zero
    assert np.linalg.norm(result.correction.offset_gauss * 100) < 1.5
