"""The simulator's scenarios: what the simulated 1056 does, as smooth closed-form trajectories.

Every scenario starts and ends at rest in the same pose, so it can repeat forever as a live
device (the trajectory is periodic) and its loops close exactly.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.simulator.trajectory import (
    EAST,
    NORTH,
    PITCH,
    ROLL,
    UP,
    YAW,
    Bump,
    Ramp,
    Trajectory,
    Wave,
)

DEG = np.pi / 180.0


def _rest(duration_s: float = 60.0) -> Trajectory:
    """Still on a table, slightly tilted, heading 40° from East."""
    return Trajectory(duration_s, [2 * DEG, -3 * DEG, 40 * DEG, 0, 0, 0], [])


def _rotate_components(t: float, turn_s: float = 4.0, swing_s: float = 4.0):
    """Full turns then swings about each sensor axis in place (the report's latency jig)."""
    components = []
    for channel in (ROLL, PITCH, YAW):
        components.append(Ramp(channel, t, t + turn_s, 2 * np.pi))
        t += turn_s + 1.0
        components.append(Wave(channel, t, t + swing_s, 60 * DEG, 0.75, ramp_s=0.6))
        t += swing_s + 1.0
    return components, t


def _rotate() -> Trajectory:
    components, t_end = _rotate_components(2.0)
    return Trajectory(t_end + 1.0, [0, 0, 0, 0, 0, 0], components)


def _figure8_components(t0: float, duration_s: float = 20.0, period_s: float = 4.0):
    t1 = t0 + duration_s
    f = 1.0 / period_s
    return [
        Wave(EAST, t0, t1, 0.40, f, ramp_s=1.5),
        Wave(NORTH, t0, t1, 0.20, 2 * f, ramp_s=1.5),
        Wave(UP, t0, t1, 0.05, 2 * f, np.pi / 2, ramp_s=1.5),
        Wave(YAW, t0, t1, 30 * DEG, f, np.pi / 2, ramp_s=1.5),
        Wave(ROLL, t0, t1, 12 * DEG, 2 * f, ramp_s=1.5),
        Wave(PITCH, t0, t1, 10 * DEG, f, np.pi / 3, ramp_s=1.5),
    ], t1


def _figure8() -> Trajectory:
    components, t_end = _figure8_components(2.0)
    return Trajectory(t_end + 2.0, [0, 0, 30 * DEG, 0, 0, 0], components)


def _walk_components(
    t: float,
    heading_rad: float,
    strides: int,
    stride_m: float = 1.4,
    stance_s: float = 0.6,
    swing_s: float = 0.5,
):
    """A foot-mounted gait: stance (foot still) then swing (lift, pitch, forward), ``strides`` times,
    a turn on the spot, and the same strides back, ending where it started."""
    components = []
    for leg_heading in (heading_rad, heading_rad + np.pi):
        for _ in range(strides):
            t += stance_s
            t_end = t + swing_s
            components += [
                Ramp(EAST, t, t_end, stride_m * np.cos(leg_heading)),
                Ramp(NORTH, t, t_end, stride_m * np.sin(leg_heading)),
                Bump(UP, t, t_end, 0.12),
                # heel off (toe down) in the first half of the swing, toe up before heel strike
                Bump(PITCH, t, t + swing_s / 2, 25 * DEG),
                Bump(PITCH, t + swing_s / 2, t_end, -20 * DEG),
            ]
            t = t_end
        t += stance_s
        if leg_heading == heading_rad:
            components.append(Ramp(YAW, t, t + 1.2, np.pi))
            t += 1.2
    return components, t


def _walk() -> Trajectory:
    components, t_end = _walk_components(2.0, heading_rad=20 * DEG, strides=8)
    # the turn adds π to yaw; a second turn at the end brings the foot back to its start pose
    components.append(Ramp(YAW, t_end, t_end + 1.2, np.pi))
    return Trajectory(t_end + 1.2 + 2.0, [0, 0, 20 * DEG, 0, 0, 0], components)


def _calibration_tumble(duration_s: float = 90.0) -> Trajectory:
    """Slow tumbling through every attitude (compass calibration), back to the start at the end.

    Eleven rolls while the pitch goes once all the way round and the heading turns once: the
    field seen by the sensor spirals over the whole sphere, both poles included (gaps ≈ 5 % of
    MotionCal's 100 regions), with wobbles about the other axes as a hand makes.
    """
    t0, t1 = 2.0, duration_s - 2.0
    return Trajectory(
        duration_s,
        [0, 0, 90 * DEG, 0, 0, 0],
        [
            Ramp(ROLL, t0, t1, 11 * 2 * np.pi),
            Ramp(PITCH, t0, t1, 2 * np.pi),
            Ramp(YAW, t0, t1, 2 * np.pi),
            # a hand never turns about one axis only: wobble about the other two
            Wave(PITCH, t0, t1, 35 * DEG, 0.21, ramp_s=2.0),
            Wave(YAW, t0, t1, 30 * DEG, 0.13, 1.0, ramp_s=2.0),
        ],
    )


def _six_faces(hold_s: float = 3.0, turn_s: float = 2.0) -> Trajectory:
    """Held still on each of its six faces in turn, as an accelerometer calibration asks, and at
    two tilts between them that check the fit: level, rolled 45°, 90° (a side), 180° (upside
    down), 270° (the other side), back level, then nose up, nose down, 45° down and level again;
    each hold ``hold_s``, back at the start at the end."""
    components, t = [], 2.0 + hold_s
    for channel, quarters in ((ROLL, (0.5, 0.5, 1, 1, 1)), (PITCH, (1, -2, 0.5, 0.5))):
        for quarter in quarters:
            components.append(Ramp(channel, t, t + turn_s * abs(quarter), quarter * np.pi / 2))
            t += turn_s * abs(quarter) + hold_s
    return Trajectory(t + 1.0, [0, 0, 30 * DEG, 0, 0, 0], components)


def _mixed() -> Trajectory:
    """Everything in one loop for the live default: rest, turns, figure-eight, a walk, rest."""
    components, t = _rotate_components(4.0, turn_s=3.0, swing_s=3.0)
    figure8, t = _figure8_components(t + 1.0, duration_s=16.0)
    walk, t = _walk_components(t + 1.0, heading_rad=0.0, strides=4)
    components += figure8 + walk
    components.append(Ramp(YAW, t, t + 1.2, np.pi))
    return Trajectory(t + 1.2 + 3.0, [0, 0, 0, 0, 0, 0], components)


SCENARIOS = {
    "rest": (_rest, "still on a table (bias, noise, drift at rest)"),
    "rotate": (_rotate, "turns and swings about each axis in place (compass-latency jig)"),
    "figure8": (_figure8, "hand-held figure-eight with translation"),
    "walk": (_walk, "foot-mounted walk out and back with stance phases"),
    "calibration-tumble": (
        _calibration_tumble,
        "slow tumbling that covers the sphere (compass calibration)",
    ),
    "six-faces": (
        _six_faces,
        "held still on each of its six faces in turn (accelerometer calibration)",
    ),
    "mixed": (_mixed, "rest, turns, figure-eight and a walk in one loop (the live default)"),
}


def build_trajectory(scenario: str) -> Trajectory:
    try:
        builder = SCENARIOS[scenario][0]
    except KeyError:
        raise ValueError(f"unknown scenario {scenario!r}; known: {', '.join(SCENARIOS)}") from None
    return builder()
