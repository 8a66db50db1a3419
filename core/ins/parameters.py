"""The ``ins`` engine's parameters: name, default, unit, meaning and bounds of each setting.

    get_engine("ins:acc_motion_noise_mps2_rthz=0.2")   # a parameter set from an engine spec
    {p.name: p.default for p in INS_PARAMETERS}        # the defaults, as the engine uses them

The defaults were chosen on recorded trials (leave-one-out where noted); the engine itself is
imuscope.core.ins.engine.
"""

from __future__ import annotations

from imuscope.core.params import Parameter

INS_PARAMETERS = (
    Parameter(
        "acc_motion_noise_mps2_rthz",
        0.14,
        "m/s²/√Hz",
        "unmodelled acceleration (impacts, vibration, "
        "mechanisation error) added to the accelerometer's own noise",
        1e-5,
        100.0,
    ),
    Parameter(
        "gyro_motion_noise_dps_rthz",
        0.14,
        "°/s/√Hz",
        "unmodelled angular rate added to the gyro's own noise",
        1e-5,
        100.0,
    ),
    Parameter(
        "acc_dynamic_noise_rts",
        0.0,
        "√s",
        "velocity noise density added per m/s² of | |f| − g | (impacts, "
        "a running foot: scale-factor, misalignment and lever-arm errors grow with the dynamics); 0.02 with "
        "gyro_dynamic_noise_rts 0.01 calibrates the 2σ band on running trials, at a cost in accuracy "
        "(docs/dead-reckoning.md)",
        0.0,
        10.0,
    ),
    Parameter(
        "gyro_dynamic_noise_rts",
        0.0,
        "√s",
        "attitude noise density added per rad/s of |ω| (gyro scale factor, misalignment, coning)",
        0.0,
        10.0,
    ),
    Parameter("zero_velocity_sd_mps", 0.01, "m/s", "how still a detected rest is held", 1e-5, 10.0),
    Parameter(
        "zero_rate_sd_dps",
        0.0,
        "°/s",
        "how still a detected rest holds the angular rate (gyro bias observed); 0: not used",
        0.0,
        100.0,
    ),
    Parameter(
        "heading_sd_deg",
        5.0,
        "°",
        "compass heading noise while the field is undisturbed",
        0.1,
        180.0,
    ),
    Parameter(
        "compass", True, "", "use the compass for the heading while the field is undisturbed"
    ),
    Parameter(
        "initial_heading_sd_deg",
        30.0,
        "°",
        "heading uncertainty at the start when the compass is used",
        0.01,
        180.0,
    ),
    Parameter(
        "smoother",
        True,
        "",
        "Rauch–Tung–Striebel smoother over the whole log (off: the filter alone)",
    ),
    Parameter(
        "stance_height_sd_m",
        0.01,
        "m",
        "foot-mounted logs: at the end of each stance the foot is at the height "
        "of the stance before, to this sd (a change beyond stance_height_gate_m is a new floor); 0: never",
        0.0,
        10.0,
    ),
    Parameter(
        "stance_height_gate_m",
        0.08,
        "m",
        "a stance this far above or below the last is a stair or a kerb, "
        "not a drift: no height update there",
        0.0,
        10.0,
    ),
    Parameter(
        "hand_tau_acc_s",
        3.0,
        "s",
        "hand-held logs with rests: the smooth engine's accelerometer time "
        "constant for the tilt (imuscope.core.ins.rest_bounded); its own default: chosen on BROAD's positions it "
        "generalised worse (benchmarks/bench_hand_rests.py)",
        0.05,
        100.0,
    ),
    Parameter(
        "hand_acc_noise_mps2_rthz",
        0.01,
        "m/s²/√Hz",
        "hand-held logs with rests: white acceleration error of "
        "the gravity-free acceleration (sets how fast the position's uncertainty grows in motion; chosen so the "
        "truth lies in 2σ as often as it should, leave-one-out on BROAD's trials with breaks)",
        1e-5,
        100.0,
    ),
    Parameter(
        "hand_acc_error_walk_mps2_rts",
        1e-4,
        "m/s²/√s",
        "hand-held logs with rests: random walk of the slowly "
        "varying acceleration error (tilt × g, accelerometer bias) between rests (leave-one-out on BROAD's "
        "trials with breaks)",
        0.0,
        10.0,
    ),
    Parameter(
        "hand_reach_m",
        0.3,
        "m",
        "hand-held logs with rests: the workspace prior, a Bayesian prior that a "
        "hand-held board stays within arm's reach of where it started: at the start of each rest the position "
        "~ N(start, reach²) per axis (imuscope.core.ins.rest_bounded); leave-one-out on BROAD's trials with breaks "
        "(benchmarks/bench_hand_rests.py); 0: none",
        0.0,
        1000.0,
    ),
    Parameter(
        "level_sd_mps2",
        0.3,
        "m/s²",
        "hand-held logs: in slow motion the horizontal specific force is taken "
        "as zero, to this sd (the tilt observed as an AHRS does); 0: never",
        0.0,
        100.0,
    ),
)
