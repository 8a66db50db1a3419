"""Markers with notes (``imuscope.core.logs.markers``): kept beside the log in ``<log>.markers.json`` so the log
is never rewritten; the recorder writes the notes given while recording beside the part that
holds each marker; a damaged markers file is named and never stops a replay."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log
from imuscope.core.logs.markers import (
    Marker,
    log_markers,
    merge_markers,
    next_number,
    read_markers_file,
    recorded_markers,
    save_markers,
    sidecar_path,
)
from imuscope.core.session.recorder import MARKER_COLUMN, Recorder
from imuscope.core.simulator import simulate
from tests.support.recordings import marked_recording

HEADER = {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}


def _blocks(seconds: float = 2.0, per_block: int = 10):
    whole = simulate("rest", duration_s=seconds, seed=3)
    return [whole.take(slice(i, i + per_block)) for i in range(0, len(whole), per_block)]


def _record(path, presses: dict[int, int], notes=(), **kwargs) -> Recorder:
    """Record 2 s in blocks of 10 samples; before block i, ``presses[i]`` markers; ``notes``: (before block, number, note)."""
    recorder = Recorder(path, HEADER, fsync=False, markers=True, **kwargs)
    for i, block in enumerate(_blocks()):
        for _ in range(presses.get(i, 0)):
            recorder.add_marker()
        for when, number, note in notes:
            if when == i:
                recorder.set_marker_note(number, note)
        recorder.on_block(block)
    return recorder


def test_notes_given_while_recording_are_kept_beside_the_log_and_read_back_with_the_markers(
    tmp_path,
):
    path = tmp_path / "walk.csv"
    # marker 1's note comes while it still waits for its sample, marker 2's long after
    recorder = _record(
        path, {3: 1, 10: 1, 20: 1}, notes=[(3, 1, "start, of the\nwalk"), (30, 2, "turn left")]
    )
    recorder.close()
    log_bytes = path.read_bytes()
    block = open_log(path).read_all()
    markers, problem = log_markers(block, path)
    assert problem is None
    assert [(m.number, m.note, m.recorded) for m in markers] == [
        (1, "start, of the walk", True),
        (2, "turn left", True),
        (3, "", True),
    ]
    marks = block.extra[MARKER_COLUMN]
    assert [m.time_s for m in markers] == pytest.approx(
        block.time_s[np.flatnonzero(np.isfinite(marks))]
    )
    document = json.loads(sidecar_path(path).read_text(encoding="utf-8"))
    assert document["imuscope_markers"] == 1 and document["log"] == "walk.csv"
    assert [entry["number"] for entry in document["markers"]] == [
        1,
        2,
    ]  # a marker without a note needs no entry
    assert path.read_bytes() == log_bytes  # the log is never touched by a note


def test_a_disk_that_refuses_the_notes_file_does_not_stop_the_recording(tmp_path):
    path = tmp_path / "walk.csv"
    sidecar_path(path).mkdir()  # the notes file cannot be written where a folder stands
    recorder = _record(path, {2: 1}, notes=[(10, 1, "lost note")])
    recorder.close()
    assert recorder.error is None and "cannot write the markers' notes" in recorder.notes_error
    assert len(open_log(path).read_all()) == 500


def test_markers_added_removed_and_noted_on_replay_round_trip_through_the_markers_file(tmp_path):
    path = tmp_path / "walk.csv"
    _record(path, {3: 1, 10: 1, 20: 1}).close()
    block = open_log(path).read_all()
    recorded = recorded_markers(block)
    assert [m.number for m in recorded] == [1, 2, 3]
    added = Marker(
        next_number(recorded), float(block.time_s[5]), "added on replay"
    )  # before marker 1
    assert added.number == 4
    shown = [
        recorded[0],
        Marker(3, recorded[2].time_s, "noted later", True),
        added,
    ]  # marker 2 removed
    save_markers(path, shown, recorded)
    markers, problem = log_markers(block, path)
    assert problem is None
    assert [(m.number, m.note, m.recorded) for m in markers] == [
        (4, "added on replay", False),
        (1, "", True),
        (3, "noted later", True),
    ]  # in time order
    assert markers[0].time_s == pytest.approx(block.time_s[5], abs=1e-6)
    assert next_number(markers, recorded) == 5  # a removed marker's number is not reused
    # nothing left to keep: the file goes
    save_markers(path, recorded, recorded)
    assert not sidecar_path(path).exists()
    assert log_markers(block, path) == (recorded, None)


def test_a_recorded_marker_keeps_the_logs_time_whatever_the_file_says():
    recorded = [Marker(1, 2.0, recorded=True)]
    merged = merge_markers(recorded, {1: (99.0, "note")})
    assert merged == [Marker(1, 2.0, "note", True)]


@pytest.mark.parametrize(
    "content, problem",
    [
        ("{", "invalid JSON"),
        ('{"markers": []}', "not an imuscope markers file"),
        ('{"imuscope_markers": 1, "markers": {}}', "'markers' must be a list"),
        (
            '{"imuscope_markers": 1, "markers": [{"number": 0, "time_s": 1}]}',
            "marker entry 1: 'number'",
        ),
        (
            '{"imuscope_markers": 1, "markers": [{"number": 2, "time_s": 1}, {"number": 5, "time_s": "x"}]}',
            "marker entry 2 (marker 5): 'time_s'",
        ),
        (
            '{"imuscope_markers": 1, "markers": [{"number": 2, "time_s": NaN}]}',
            "NaN is not a number",
        ),
        (
            '{"imuscope_markers": 1, "markers": [{"number": 2, "time_s": 1, "note": 3}]}',
            "'note' must be text",
        ),
        (
            '{"imuscope_markers": 1, "markers": [{"number": 2, "time_s": 1}, {"number": 2, "time_s": 3}]}',
            "listed twice",
        ),
        (
            '{"imuscope_markers": 1, "markers": [], "removed": ["2"]}',
            "'removed' must be a list of marker numbers",
        ),
    ],
)
def test_a_damaged_markers_file_is_named_with_its_problem_and_the_recorded_markers_stay(
    tmp_path, content, problem
):
    path = tmp_path / "walk.csv"
    _record(path, {3: 1}).close()
    sidecar = sidecar_path(path)
    sidecar.write_text(content, encoding="utf-8")
    with pytest.raises(LogFormatError, match=re.escape(problem)) as error:
        read_markers_file(sidecar)
    assert str(sidecar) in str(error.value)
    block = open_log(path).read_all()
    markers, message = log_markers(block, path)
    assert (
        [m.number for m in markers] == [1]
        and str(sidecar) in message
        and problem.split(":")[0] in message
    )
    assert sidecar.read_text(encoding="utf-8") == content  # reading never mends or replaces it


def test_a_long_note_is_cut_and_a_plot_label_shortened():
    from imuscope.core.logs.markers import MAX_NOTE_CHARS, clean_note

    assert len(clean_note("x" * 500)) == MAX_NOTE_CHARS
    assert Marker(3, 0.0, "a note far too long for a plot's label").label == "3 a note far too lo…"
    assert Marker(3, 0.0, "first loop starts").label == "3 first loop starts"
    assert Marker(3, 0.0).label == "3"


def test_imuscope_info_and_the_report_list_the_markers_with_their_notes(tmp_path, capsys):
    from imuscope.app.cli import main

    path = tmp_path / "walk.csv"
    _record(path, {3: 1, 10: 1}, notes=[(5, 1, "<b>start</b> & go")]).close()
    block = open_log(path).read_all()
    recorded = recorded_markers(block)
    save_markers(path, [*log_markers(block, path)[0], Marker(3, 1.5, "added later")], recorded)
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert "markers          3" in text
    assert (
        f"  1 at {recorded[0].time_s:.3f} s  <b>start</b> & go" in text
        and "  3 at 1.500 s  added later  (added)" in text
    )
    assert main(["info", str(path), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)["logs"][0]
    assert facts["markers"] == 3
    assert [(m["number"], m["note"], m["from"]) for m in facts["marker_list"]] == [
        (1, "<b>start</b> & go", "log"),
        (2, "", "log"),
        (3, "added later", "added"),
    ]

    out = tmp_path / "walk.html"
    assert main(["report", str(path), "--out", str(out), "--no-scores"]) == 0
    page = out.read_text(encoding="utf-8")
    assert "<td>&lt;b&gt;start&lt;/b&gt; &amp; go</td>" in page and "<b>start</b>" not in page
    assert "<th>3 (added)</th><td>1.500</td><td>added later</td>" in page
    assert "<h2>Between the markers</h2>" in page  # 1 → 2 → 3, notes escaped
    assert (
        "<tr><th>1 → 2</th><td>&lt;b&gt;start&lt;/b&gt; &amp; go → –</td>" in page
        and "<th>2 → 3</th>" in page
    )

    sidecar_path(path).write_text("[]", encoding="utf-8")  # damaged: named, the log still reads
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert (
        "markers          2" in text
        and "markers file" in text
        and "not an imuscope markers file" in text
    )


def test_process_measures_the_trajectory_between_each_marker_and_the_next(tmp_path, capsys):
    import csv

    from imuscope.app.cli import main
    from imuscope.core.motion.distance import summarise_trajectory

    path = marked_recording(tmp_path / "walk.csv", "walk", 6.0, seed=2, presses=(250, 900))
    block = open_log(path).read_all()
    recorded = recorded_markers(block)
    save_markers(
        path,
        [Marker(1, recorded[0].time_s, "start", True), recorded[1], Marker(3, 5.0, "added")],
        recorded,
    )
    out = tmp_path / "walk-results.csv"
    assert main(["process", str(path), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    segments = summary["marker_segments"]
    assert [(s["from"], s["to"], s["from_note"], s["to_note"]) for s in segments] == [
        (1, 2, "start", ""),
        (2, 3, "", "added"),
    ]
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(handle))
    time_s = np.array([float(r["time_s"]) for r in rows])
    pos = np.array([[float(r[f"pos_{a}_m"]) for a in "xyz"] for r in rows])
    vel = np.array([[float(r[f"vel_{a}_mps"]) for a in "xyz"] for r in rows])
    for segment in segments:  # the figures of the results file's own rows between the two markers
        inside = (time_s >= segment["start_s"] - 1e-9) & (time_s <= segment["stop_s"] + 1e-9)
        expected = summarise_trajectory(time_s[inside], pos[inside], vel[inside])
        assert segment["trajectory"]["path_m"] == pytest.approx(expected.path_m, rel=1e-4)
        assert segment["trajectory"]["end_to_start_m"] == pytest.approx(
            expected.end_to_start_m, rel=1e-4, abs=1e-5
        )
    assert segments[0]["trajectory"]["path_m"] > 1.0  # the walk moved between them
    assert (
        main(["process", str(path), "--out", str(out), "--start-s", "2.0"]) == 0
    )  # marker 1 is cut away
    text = capsys.readouterr().err
    assert (
        "markers 1→2" not in text and "  markers 2→3 (– → added), " in text and " s: path " in text
    )
