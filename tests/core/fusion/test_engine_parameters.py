"""Engine parameters: declared per engine, true to what each engine runs with, set through a spec
("vqf:tauMag=15"), refused with a clear message when wrong, and really in force."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from vqf import VQF

from imuscope.core.fusion import ENGINES, engine_spec, get_engine, parse_engine_spec
from imuscope.core.fusion.imufusion_engine import ImufusionEngine
from imuscope.core.fusion.registry import split_spec_list, sweep_specs
from imuscope.core.fusion.seed import SeedEngine
from imuscope.core.motion.pipeline import process_block
from imuscope.core.simulator import simulate


@pytest.fixture(scope="module")
def figure8():
    return simulate("figure8", duration_s=12.0, seed=1)


def test_the_declared_defaults_are_what_each_engine_runs_with_unset():
    vqf_defaults = VQF(0.004).params
    for name in ("vqf", "vqf-offline"):
        declared = {p.name: p.default for p in ENGINES[name].parameters}
        assert declared == vqf_defaults  # every VQF parameter, with VQF's own default
    compass_lag = {
        "compass_lag_auto": True,
        "compass_lag_samples": 0.0,
    }  # smooth's own, beside VQF's
    for name, tau_mag, own in (("tuned", 20.0, {}), ("smooth", 20.0, compass_lag)):
        declared = {p.name: p.default for p in ENGINES[name].parameters}
        assert declared == {**vqf_defaults, "tauMag": tau_mag, **own}
        assert get_engine(name).parameter_values()["tauMag"] == tau_mag
    smooth = inspect.signature(ENGINES["smooth"].__init__).parameters
    assert {name: smooth[name].default for name in compass_lag} == compass_lag
    for cls in (ImufusionEngine, SeedEngine):
        signature = inspect.signature(cls.__init__).parameters
        for p in cls.parameters:
            assert (
                signature[p.name].default == p.default and type(signature[p.name].default) is p.kind
            )
    assert [p.name for p in ENGINES["seed-compass"].parameters] == ["init_samples"]


def test_every_default_is_inside_its_own_range_and_reads_back():
    for cls in ENGINES.values():
        for p in cls.parameters:
            assert p.check(p.default) == p.default
            assert p.parse(p.value_text(p.default)) == p.default


def test_a_spec_reaches_the_library_and_changes_the_attitude(figure8):
    engine = get_engine("vqf:tauMag=2,tauAcc=1.5")
    tuned = engine.process(figure8)
    assert engine._vqf.params["tauMag"] == 2.0 and engine._vqf.params["tauAcc"] == 1.5
    direct = get_engine("vqf", tauMag=2.0, tauAcc=1.5).process(figure8)
    np.testing.assert_array_equal(tuned.quat, direct.quat)
    default = get_engine("vqf").process(figure8)
    assert np.max(np.abs(tuned.quat - default.quat)) > 1e-3


def test_switching_off_bias_estimation_leaves_the_bias_at_zero(figure8):
    still = simulate("rest", duration_s=6.0, seed=3)  # the simulated unit has a gyro bias
    on = get_engine("vqf").process(still).diagnostics["gyro_bias_dps"]
    off = (
        get_engine("vqf:motionBiasEstEnabled=off,restBiasEstEnabled=false")
        .process(still)
        .diagnostics["gyro_bias_dps"]
    )
    assert np.max(np.abs(on[-1])) > 0.05
    assert np.all(off == 0.0)


def test_fusion_gain_zero_is_the_gyro_alone(figure8):
    from imuscope.core.analysis.truth import truth_scores

    def heading_error(spec):
        results = process_block(figure8, engine=spec, zupt=False)
        return truth_scores(
            results.quat, figure8.true_quat, results.pos_m, figure8.true_pos_m, figure8.moving
        )["total_rmse_deg"]

    assert heading_error("fusion:gain=0") > heading_error(
        "fusion"
    )  # no correction: the bias drifts


def test_seed_window_sets_its_look_ahead():
    assert get_engine("seed").lookahead_samples == 5
    assert get_engine("seed:window_samples=20").lookahead_samples == 10


def test_a_tuned_engine_splits_and_resumes_like_one_run(figure8):
    whole = get_engine("vqf:tauMag=3,restThGyr=1").process(figure8).quat
    first = get_engine("vqf:tauMag=3,restThGyr=1")
    head = first.update(figure8.take(slice(0, 1000))).quat
    second = get_engine("vqf:tauMag=3,restThGyr=1")
    second.set_state(first.get_state())
    tail = second.process(figure8.take(slice(1000, None))).quat
    np.testing.assert_allclose(np.concatenate([head, tail]), whole, atol=1e-12)


@pytest.mark.parametrize(
    "spec, words",
    [
        ("vqf:tauMagic=3", ["'vqf'", "no parameter 'tauMagic'", "tauAcc, tauMag"]),
        ("vqf:tauMag=-3", ["'vqf'", "tauMag = -3", "0.01 … 1000 s"]),
        ("vqf:tauMag=fast", ["tauMag is a number", "'fast'"]),
        ("vqf:tauMag=inf", ["finite"]),
        ("seed:window_samples=2.5", ["window_samples is a whole number"]),
        ("vqf:restBiasEstEnabled=maybe", ["on or off"]),
        ("vqf:tauMag", ["not NAME=VALUE"]),
        ("vqf:tauMag=1,tauMag=2", ["tauMag is set twice"]),
        ("seed-compass:window_samples=4", ["no parameter 'window_samples'", "init_samples"]),
        ("madgwick:beta=0.1", ["unknown engine 'madgwick'", "vqf"]),
    ],
)
def test_a_wrong_spec_says_what_is_wrong(spec, words):
    with pytest.raises(ValueError) as raised:
        get_engine(spec)
    for word in words:
        assert word in str(raised.value)


def test_the_canonical_spec_leaves_out_defaults_and_keeps_the_declared_order():
    assert engine_spec("vqf", {"tauMag": 9.0}) == "vqf"
    assert engine_spec("vqf", {"restThGyr": 1.0, "tauAcc": 2.0}) == "vqf:tauAcc=2,restThGyr=1"
    assert engine_spec("tuned", {"tauMag": 9.0}) == "tuned:tauMag=9"  # its own default is 20 s
    assert (
        engine_spec("vqf", {"magDistRejectionEnabled": False})
        == "vqf:magDistRejectionEnabled=false"
    )
    for spec in (
        "vqf:tauAcc=2,restThGyr=1",
        "fusion:gain=0.25,bias_period_s=5",
        "seed:window_samples=4",
    ):
        name, values = parse_engine_spec(spec)
        assert engine_spec(name, values) == spec == get_engine(spec).spec
    assert get_engine(" vqf : restThGyr=1 , tauAcc=2 ").spec == "vqf:tauAcc=2,restThGyr=1"
    assert parse_engine_spec("default:tauMag=3") == ("tuned", {"tauMag": 3.0})
    assert parse_engine_spec("default:tauMag=3", offline=True) == ("smooth", {"tauMag": 3.0})


def test_a_list_of_specs_splits_where_an_engine_starts():
    assert split_spec_list("tuned,vqf:tauMag=15,tauAcc=2,fusion:gain=0.3") == [
        "tuned",
        "vqf:tauMag=15,tauAcc=2",
        "fusion:gain=0.3",
    ]
    assert split_spec_list(" smooth , ,seed ") == ["smooth", "seed"]


def test_a_sweep_gives_every_combination_once():
    specs = sweep_specs(["vqf", "tuned:tauAcc=2"], ["tauMag=5,9", "restThGyr=1,2"])
    assert specs == [
        "vqf:tauMag=5,restThGyr=1",
        "vqf:tauMag=5",
        "vqf:restThGyr=1",
        "vqf",
        "tuned:tauAcc=2,tauMag=5,restThGyr=1",
        "tuned:tauAcc=2,tauMag=5",
        "tuned:tauAcc=2,tauMag=9,restThGyr=1",
        "tuned:tauAcc=2,tauMag=9",
    ]
    assert sweep_specs(["vqf:tauMag=3"], ["tauMag=3,4"]) == [
        "vqf:tauMag=3",
        "vqf:tauMag=4",
    ]  # the sweep wins
    with pytest.raises(ValueError, match="engine 'fusion' has no parameter 'tauMag'"):
        sweep_specs(["vqf", "fusion"], ["tauMag=5,9"])
    with pytest.raises(ValueError, match="not NAME=VALUE"):
        sweep_specs(["vqf"], ["tauMag"])


# --- the stationary detector's thresholds, set the same way ------------------------------------
def test_a_detector_spec_sets_thresholds_over_its_preset():
    from imuscope.core.motion.zupt import (
        ZUPT_PRESETS,
        ZuptParams,
        detector_spec,
        parse_detector_spec,
        with_zupt_preset,
    )

    assert parse_detector_spec("foot") == ("foot", {})
    assert parse_detector_spec("foot:gyro_threshold_dps=40,window_s=0.05") == (
        "foot",
        {"gyro_threshold_dps": 40.0},
    )
    assert (
        detector_spec("hand", {"window_s": 0.2, "gyro_threshold_dps": 8.0}) == "hand:window_s=0.2"
    )
    profile = with_zupt_preset({"zupt": {"gyro_threshold_dps": 3.0}}, "foot:gyro_threshold_dps=40")
    assert ZuptParams.from_profile(profile) == ZuptParams(
        window_s=ZUPT_PRESETS["foot"].window_s,
        acc_tolerance_g=ZUPT_PRESETS["foot"].acc_tolerance_g,
        gyro_threshold_dps=40.0,
    )
    for spec, words in (
        ("walk", "unknown ZUPT preset 'walk'; expected one of hand, foot"),
        ("foot:gyro=3", "the foot detector has no parameter 'gyro'; its parameters: window_s"),
        ("hand:window_s=0", "the hand detector: window_s = 0 is outside its range 0.004 … 10 s"),
    ):
        with pytest.raises(ValueError) as raised:
            parse_detector_spec(spec)
        assert words in str(raised.value)


def test_a_looser_detector_finds_more_stillness_and_a_stricter_less():
    from imuscope.core.motion.zupt import with_zupt_preset

    walk = simulate("walk", duration_s=15.0, seed=2)

    def still(spec):
        return process_block(walk, engine="tuned", profile=with_zupt_preset(None, spec)).stationary

    default = still("hand")
    loose = still("hand:gyro_threshold_dps=60,acc_tolerance_g=0.2")
    strict = still("hand:window_s=0.5")
    assert loose.sum() > default.sum() > strict.sum() > 0
    assert np.all(loose[default]) and np.all(
        default[strict]
    )  # each finds what the stricter one does


def test_a_detector_sweep_combines_its_thresholds_over_the_base_preset():
    from imuscope.core.motion.zupt import detector_sweep

    assert detector_sweep(None, []) == [None]  # no sweep: the profile's own detector
    assert detector_sweep(None, ["gyro_threshold_dps=4,8"]) == ["hand:gyro_threshold_dps=4", "hand"]
    assert detector_sweep("foot:window_s=0.2", ["gyro_threshold_dps=60,30"]) == [
        "foot:window_s=0.2",
        "foot:window_s=0.2,gyro_threshold_dps=30",
    ]
    with pytest.raises(ValueError, match="outside its range"):
        detector_sweep(None, ["window_s=0,1"])


def test_a_spec_keeps_every_digit_it_was_given():
    engine = get_engine("vqf:tauMag=123.456789,biasVerticalForgettingFactor=0.000012345")
    assert engine.spec == "vqf:tauMag=123.456789,biasVerticalForgettingFactor=1.2345e-05"
    assert get_engine(engine.spec).parameter_values() == engine.parameter_values()
