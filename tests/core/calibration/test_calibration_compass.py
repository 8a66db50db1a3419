"""Compass fit, quality metrics and export formats on synthetic captures with known hard/soft iron."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imuscope.core.calibration.compass import evaluate
from imuscope.core.calibration.compass_capture import CompassCapture
from imuscope.core.calibration.compass_correction import CompassCorrection
from imuscope.core.calibration.compass_fit import fit_ellipsoid
from imuscope.core.calibration.compass_formats import (
    correction_from_any,
    from_fusion,
    from_magneto,
    from_phidget13,
    load_calibration,
    phidget13_apply,
    save_calibration,
    calibration_json,
    to_fusion,
    to_magneto,
    to_phidget13,
)
from imuscope.core.calibration.compass_quality import (
    N_REGIONS,
    REGION_CENTRES,
    QualityGate,
    CompassMetrics,
    compute_metrics,
    dip_angles_deg,
    gaps_pct,
    region_index,
)
from imuscope.core.errors import CalibrationError
from imuscope.core.samples import SampleBlock


def random_unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def random_iron(rng):
    """Field 0.3–0.6 G, hard iron up to 1 G per axis, symmetric soft iron up to ±20 %."""
    field = rng.uniform(0.3, 0.6)
    hard = rng.uniform(-1.0, 1.0, 3)
    a = rng.uniform(-0.2, 0.2, (3, 3))
    soft = np.eye(3) + np.triu(a) + np.triu(a, 1).T
    return field, hard, soft


def capture(rng, field, hard, soft, n=650, noise=1.1e-3, outliers=0):
    true = random_unit(rng, n) * field
    raw = true @ soft.T + hard + rng.normal(0, noise, (n, 3))
    if outliers:
        raw[:outliers] += rng.normal(0, 0.3, (outliers, 3))
    return raw


@pytest.mark.parametrize("seed", range(8))
def test_fit_recovers_random_hard_and_soft_iron_on_held_aside_samples(seed):
    rng = np.random.default_rng(seed)
    field, hard, soft = random_iron(rng)
    fit = fit_ellipsoid(capture(rng, field, hard, soft, outliers=15), expected_field_gauss=field)
    assert fit.stage == "full"
    held_true = random_unit(rng, 5000) * field  # directions the fit never saw, noise-free
    corrected = fit.correction.apply(held_true @ soft.T + hard)
    cos = np.sum(corrected * held_true, axis=1) / (np.linalg.norm(corrected, axis=1) * field)
    direction_error_deg = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    norm_error_pct = np.abs(np.linalg.norm(corrected, axis=1) / field - 1) * 100
    assert direction_error_deg.max() < 0.5
    assert norm_error_pct.max() < 0.5
    # the fitted field (no expected value) matches the truth up to the soft iron's volume scale
    assert fit.fitted_field_gauss == pytest.approx(field * np.cbrt(np.linalg.det(soft)), rel=0.01)


def test_outliers_are_trimmed_and_do_not_move_the_offset():
    rng = np.random.default_rng(42)
    field, hard, soft = 0.5, np.array([0.3, -0.2, 0.1]), np.eye(3)
    raw = capture(rng, field, hard, soft, outliers=40)
    robust = fit_ellipsoid(raw, stage="offset")
    plain = fit_ellipsoid(raw, stage="offset", robust=False)
    assert np.linalg.norm(robust.correction.offset_gauss - hard) < 1e-3
    assert np.linalg.norm(plain.correction.offset_gauss - hard) > np.linalg.norm(
        robust.correction.offset_gauss - hard
    )
    assert not robust.inliers[:40].all() and robust.inliers[40:].mean() > 0.98


def test_stage_follows_coverage_and_count():
    rng = np.random.default_rng(3)
    full = capture(rng, 0.5, np.zeros(3), np.eye(3), n=400)
    assert fit_ellipsoid(full).stage == "full"
    assert fit_ellipsoid(full[:120]).stage == "diag"
    assert fit_ellipsoid(full[:60]).stage == "offset"
    hemisphere = full[full[:, 2] < -0.1]  # only the southern part: too little to pin the gains
    assert fit_ellipsoid(hemisphere).stage == "offset"
    with pytest.raises(CalibrationError, match="at least 40"):
        fit_ellipsoid(full[:20])


def test_regions_are_equal_area_and_centres_in_their_regions():
    rng = np.random.default_rng(0)
    counts = np.bincount(region_index(random_unit(rng, 400_000)), minlength=N_REGIONS)
    assert counts.min() > 0.93 * 4000 and counts.max() < 1.07 * 4000  # equal area: 1 % each
    assert np.array_equal(region_index(REGION_CENTRES[1:-1]), np.arange(1, 99))
    assert gaps_pct(np.zeros(100)) == 100 and gaps_pct(np.full(100, 3)) == 0
    assert gaps_pct(np.r_[np.ones(10), np.full(90, 2)]) == pytest.approx(10 * 0.2 + 90 * 0.01)


def test_metrics_on_sphere_and_on_bad_clouds():
    rng = np.random.default_rng(1)
    good = compute_metrics(random_unit(rng, 650) * 0.5, 0.5)
    assert (
        good.gaps_pct < 2
        and good.variance_pct < 0.01
        and good.wobble_pct < 2.5
        and good.fit_error_pct < 0.01
    )
    shifted = compute_metrics(random_unit(rng, 650) * 0.5 + [0.1, 0, 0], 0.5)  # 20 % off-centre
    assert shifted.wobble_pct > 5
    squashed = compute_metrics(random_unit(rng, 650) * [0.5, 0.5, 0.4], 0.5)
    assert squashed.variance_pct > 4.5 and squashed.fit_error_pct > 5


def test_gate_has_hysteresis():
    gate = QualityGate()
    ok = CompassMetrics(10, 3, 3, 3)
    between = CompassMetrics(17, 4.8, 4.5, 5.5)  # over the accept limits, under the withdraw limits
    bad = CompassMetrics(25, 3, 3, 3)
    assert not gate.update(between)
    assert gate.update(ok)
    assert gate.update(between)  # stays accepted
    assert not gate.update(bad)
    assert not gate.update(between)


def test_dip_angle_constant_for_a_correct_calibration():
    field_enu = np.array([0.0, 0.20, -0.45])
    rotations = Rotation.random(300, random_state=7)
    acc = rotations.inv().apply([0, 0, 1.0])  # gravity reading (+1 g up) in the sensor frame
    mag = rotations.inv().apply(field_enu)
    dips = dip_angles_deg(mag, acc)
    assert np.allclose(dips, np.degrees(np.arctan2(0.45, 0.20)), atol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_exports_reproduce_the_corrected_field_and_round_trip(seed, tmp_path):
    rng = np.random.default_rng(100 + seed)
    field, hard, soft = random_iron(rng)
    hard = hard * 0.5  # keep within Phidgets' ±5 G (always) — values are gauss
    correction = fit_ellipsoid(
        capture(rng, field, hard, soft), expected_field_gauss=field
    ).correction
    raw = capture(rng, field, hard, soft, n=200)
    ours = correction.apply(raw)
    p13 = to_phidget13(correction)
    assert list(p13) == [
        "magField",
        "offset0",
        "offset1",
        "offset2",
        "gain0",
        "gain1",
        "gain2",
        "T0",
        "T1",
        "T2",
        "T3",
        "T4",
        "T5",
    ]
    assert p13["magField"] == pytest.approx(field)
    assert all(abs(p13[f"gain{i}"] * field - correction.matrix[i, i]) < 1e-12 for i in range(3))
    np.testing.assert_allclose(phidget13_apply(p13, raw), ours, atol=1e-12)  # the driver's formula
    fusion = to_fusion(correction)
    np.testing.assert_allclose(
        (raw - fusion["hardIronOffset"]) @ np.array(fusion["softIronMatrix"]).T, ours, atol=1e-12
    )
    magneto = to_magneto(correction)
    np.testing.assert_allclose(
        (raw - magneto["b"]) @ np.array(magneto["A_inv"]).T, ours, atol=1e-12
    )
    for back in (
        from_phidget13(p13),
        from_phidget13(list(p13.values())),
        from_fusion(fusion, field),
        from_magneto(magneto),
    ):
        np.testing.assert_allclose(back.apply(raw), ours, atol=1e-12)
    path = tmp_path / "cal.json"
    save_calibration(
        path,
        calibration_json(correction, {"gaps_pct": 1.0}, {"serial": "301234", "points_used": 650}),
    )
    np.testing.assert_allclose(load_calibration(path).apply(raw), ours, atol=1e-12)


def test_out_of_range_and_singular_corrections_are_refused_with_the_reason():
    with pytest.raises(CalibrationError, match="offset0 = 6"):
        to_phidget13(CompassCorrection([6.0, 0, 0], np.eye(3) * 0.5, 0.5))
    with pytest.raises(CalibrationError, match="gain1 = 20"):
        to_phidget13(CompassCorrection([0, 0, 0], np.diag([0.5, 10.0, 0.5]), 0.5))
    with pytest.raises(CalibrationError, match="not invertible"):
        CompassCorrection(np.zeros(3), np.diag([1.0, 1.0, 0.0]), 0.5).validate()
    with pytest.raises(CalibrationError, match="nearly singular"):
        CompassCorrection(np.zeros(3), np.diag([1.0, 1.0, 1e-5]), 0.5).validate()
    with pytest.raises(CalibrationError, match="magField"):
        from_phidget13([0.01, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0])
    with pytest.raises(CalibrationError, match="13 numbers"):
        from_phidget13([1, 2, 3])
    with pytest.raises(CalibrationError, match="no compass correction"):
        correction_from_any({"foo": 1})


def test_barely_rotating_capture_is_refused_for_coverage():
    rng = np.random.default_rng(9)
    directions = np.array([0.3, 0.2, -0.9]) + rng.normal(0, 0.05, (500, 3))  # a small patch
    raw = directions / np.linalg.norm(directions, axis=1, keepdims=True) * 0.5 + [0.1, 0, 0]
    result = evaluate(raw)
    assert not result.accepted and "coverage" in result.reason


def test_live_capture_keeps_a_bounded_buffer_and_improves_coverage():
    rng = np.random.default_rng(11)
    field, hard, soft = 0.5, np.array([0.2, -0.1, 0.3]), np.diag([1.1, 0.95, 1.0])
    cap = CompassCapture(capacity=650)
    # first a long dwell on one hemisphere, then the rest of the sphere
    north = random_unit(rng, 3000)
    north[:, 2] = np.abs(north[:, 2])
    south = random_unit(rng, 1500)
    south[:, 2] = -np.abs(south[:, 2])
    gate_history = []
    for part in np.array_split(np.vstack([north, south]) * field, 45):
        raw = part @ soft.T + hard + rng.normal(0, 1e-3, part.shape)
        cap.add(SampleBlock(time_s=np.arange(len(raw)) * 0.004, mag_gauss=raw))
        metrics = cap.update()
        gate_history.append(cap.model)
        assert len(cap.mag) <= 650
    assert cap.readings_seen == 4500
    assert (
        metrics.gaps_pct < 15 and cap.accepted and cap.model == "full" and gate_history[5] != "full"
    )
    counts = cap.region_counts()
    assert counts.max() < 4 * max(np.median(counts), 1)  # crowded regions thinned out
    result = cap.result()
    assert result.accepted, result.reason
    assert np.linalg.norm(result.correction.offset_gauss - hard) < 3e-3


def test_live_buffer_spreads_even_without_refits():
    """Readings added in one go (no fit yet) still thin out crowded places, not new ones."""
    rng = np.random.default_rng(12)
    field = 0.45
    directions = np.vstack(
        [
            np.tile([0.0, 0.0, 1.0], (3000, 1)) + rng.normal(0, 0.02, (3000, 3)),  # a long dwell
            random_unit(rng, 3000),
        ]
    )
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    cap = CompassCapture()
    cap.add(
        SampleBlock(time_s=np.arange(6000) * 0.004, mag_gauss=directions * field + [0.1, 0.0, -0.1])
    )
    assert len(cap.mag) == 650
    buffered = region_index(cap.mag - [0.1, 0.0, -0.1])
    assert np.count_nonzero(buffered == 0) < 100  # the dwell (north cap) no longer dominates
    assert len(np.unique(buffered)) > 90


def test_a_still_board_covers_one_region_whatever_the_fit_did():
    from imuscope.core.simulator import simulate

    block = simulate("rest", 20.0, seed=1)
    result = evaluate(
        np.where(block.mag_valid[:, None], block.mag_gauss, np.nan),
        block.acc_g,
        block.time_s,
        block.gyro_dps,
    )
    # the fit shrinks to a 0.002 G sphere around the noise; its "directions" would cover everything
    assert result.fit.fitted_field_gauss < 0.01 and not result.fit_plausible
    assert result.regions_covered == 1 and result.metrics.gaps_pct >= 98.0
    assert not result.accepted and result.model is None
    assert len(result.reasons) == len(set(result.reasons)) == 2 and result.dip == {}
    live = CompassCapture()
    for start in np.arange(0, 20, 1.0):
        live.add(block.slice_time(start, start + 1.0))
        live.update()
    assert not live.plausible and not live.accepted
    assert np.count_nonzero(live.region_counts()) == 1  # one dot lit, not a hundred


def test_a_fit_far_from_the_expected_field_is_not_used():
    rng = np.random.default_rng(5)
    raw = capture(rng, 0.5, np.array([0.1, 0.0, 0.0]), np.eye(3))
    assert evaluate(raw, expected_field_gauss=0.5).accepted
    far = evaluate(
        raw, expected_field_gauss=0.3
    )  # the user's place says 0.3 G: 0.5 G is not that field
    assert (
        not far.accepted
        and not far.fit_plausible
        and "more than 30% from the expected" in far.reason
    )
    assert far.as_json()["offset_gauss"] is None


def test_graded_result_thresholds():
    """Full below 15 % gaps, hard-iron below 60 %, refused beyond: on caps of a sphere."""
    rng = np.random.default_rng(8)
    field, hard = 0.5, np.array([0.2, -0.1, 0.05])
    models = {}
    for keep_z_above in (-1.1, -0.2, 0.45, 0.8):
        true = random_unit(rng, 3000) * field
        true = true[true[:, 2] / field > keep_z_above]
        result = evaluate(true + hard + rng.normal(0, 1e-3, true.shape))
        models[keep_z_above] = (result.model, result.metrics.gaps_pct)
        if result.model == "hard-iron":
            assert np.linalg.norm(result.correction.offset_gauss - hard) < 2e-3
            assert result.offset_sigma_gauss is not None and result.soft_iron_source == "identity"
    assert models[-1.1][0] == "full" and models[-1.1][1] < 15
    assert models[-0.2][0] == "hard-iron" and 15 <= models[-0.2][1] < 60
    assert models[0.8][0] is None and models[0.8][1] >= 60
