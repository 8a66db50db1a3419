"""Markers set while recording: a ``marker`` column holding each marker's number on the sample
recorded next, empty elsewhere; it reads back, survives a new file after a replug (each part
with the notes of its own markers beside it), and is absent unless asked for."""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.core.devices.base import DeviceEvent
from imuscope.core.logs import open_log
from imuscope.core.logs.markers import log_markers
from imuscope.core.session.recorder import MARKER_COLUMN, Recorder
from imuscope.core.simulator import simulate

HEADER = {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}


def _blocks(seconds: float = 2.0, per_block: int = 25):
    whole = simulate("rest", duration_s=seconds, seed=3)
    return [whole.take(slice(i, i + per_block)) for i in range(0, len(whole), per_block)], whole


@pytest.mark.parametrize(
    "truth", [None, True]
)  # columns from the first block, or declared up front
def test_a_marker_lands_on_the_next_sample_recorded(tmp_path, truth):
    blocks, whole = _blocks()
    path = tmp_path / "marked.csv"
    recorder = Recorder(path, HEADER, fsync=False, markers=True, truth=truth)
    numbers = []
    for i, block in enumerate(blocks):
        if i in (3, 10):
            numbers.append(recorder.add_marker())
        if i == 15:  # two presses before the next block: two consecutive samples
            numbers += [recorder.add_marker(), recorder.add_marker()]
        recorder.on_block(block)
    recorder.close()
    assert numbers == [1, 2, 3, 4] and recorder.error is None
    block = open_log(path).read_all()
    assert len(block) == len(whole)
    marks = block.extra[MARKER_COLUMN]
    at = np.flatnonzero(np.isfinite(marks))
    np.testing.assert_array_equal(at, [3 * 25, 10 * 25, 15 * 25, 15 * 25 + 1])
    np.testing.assert_array_equal(marks[at], [1, 2, 3, 4])
    np.testing.assert_allclose(
        block.acc_g, whole.acc_g, atol=2e-6
    )  # the samples themselves untouched


def test_a_new_file_after_a_replug_keeps_the_marker_column_and_the_numbering(tmp_path):
    blocks, _ = _blocks(1.0)
    path = tmp_path / "replug.csv"
    recorder = Recorder(path, HEADER, fsync=False, markers=True, new_file_on_reconnect=True)
    recorder.add_marker()
    for block in blocks[:5]:
        recorder.on_block(block)
    recorder.on_event(DeviceEvent("reconnected"))
    recorder.drain()
    recorder.add_marker()
    for block in blocks[5:]:
        recorder.on_block(block)
    recorder.set_marker_note(2, "after the replug")
    recorder.set_marker_note(1, "before it")
    recorder.close()
    first, second = (open_log(p).read_all() for p in recorder.paths)
    assert len(recorder.paths) == 2
    assert np.nanmax(first.extra[MARKER_COLUMN]) == 1 and second.extra[MARKER_COLUMN][0] == 2
    # each note beside the part of the recording that holds its marker (imuscope.core.logs.markers)
    assert [(m.number, m.note) for m in log_markers(first, recorder.paths[0])[0]] == [
        (1, "before it")
    ]
    assert [(m.number, m.note) for m in log_markers(second, recorder.paths[1])[0]] == [
        (2, "after the replug")
    ]
    with pytest.raises(ValueError, match="no marker 3"):
        recorder.set_marker_note(3, "a marker never set")


def test_without_markers_the_log_has_no_marker_column(tmp_path):
    blocks, _ = _blocks(0.5)
    recorder = Recorder(tmp_path / "plain.csv", HEADER, fsync=False)
    for block in blocks:
        recorder.on_block(block)
    with pytest.raises(ValueError, match="without a marker column"):
        recorder.add_marker()
    recorder.close()
    assert MARKER_COLUMN not in open_log(tmp_path / "plain.csv").read_all().extra
