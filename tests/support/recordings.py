"""Recordings the tests make: simulator scenarios written as logs by the project's own writers."""

from __future__ import annotations

from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import ErrorModel, simulate


def simulated_log(path, scenario: str, seconds: float, seed: int, **header):
    """A CSV v1 log of a simulator scenario (ground truth included), written by the project's
    own writer; ``header`` adds to / replaces the device and data interval keys."""
    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.simulator import simulate

    with CsvV1Writer(
        path, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4, **header}
    ) as writer:
        writer.write(simulate(scenario, duration_s=seconds, seed=seed))
    return path


def marked_recording(
    path, scenario: str, seconds: float, seed: int, presses, truth: bool | None = None
):
    """A recording of a simulator scenario made by the app's recorder with M pressed before each
    sample index in ``presses`` (markers 1, 2, … on those samples); returns ``path``."""
    from imuscope.core.session.recorder import Recorder
    from imuscope.core.simulator import simulate

    whole = simulate(scenario, duration_s=seconds, seed=seed)
    recorder = Recorder(
        path,
        {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4},
        fsync=False,
        markers=True,
        truth=truth,
    )
    edges = [0, *presses, len(whole)]
    for start, stop in zip(edges[:-1], edges[1:]):
        if start:
            recorder.add_marker()
        recorder.on_block(whole.take(slice(start, stop)))
    recorder.close()
    return path


def tumble_then_rotate(seed: int, errors: ErrorModel) -> SampleBlock:
    """A long capture: the tumble, then turns about each axis."""
    tumble = simulate("calibration-tumble", None, seed=seed, errors=errors)
    rotate = simulate("rotate", None, seed=seed, errors=errors)
    rotate.time_s = rotate.time_s + tumble.time_s[-1] + 0.004
    return SampleBlock.concat([tumble, rotate])
