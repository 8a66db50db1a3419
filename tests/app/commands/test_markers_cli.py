"""``imuscope markers``: a log's markers listed and changed headless, kept beside the log as the
window keeps them; every change checked before anything is written."""

from __future__ import annotations

import json

import pytest

from imuscope.app.cli import main
from imuscope.core.logs import open_log
from imuscope.core.logs.markers import log_markers, sidecar_path
from tests.support.recordings import marked_recording


@pytest.fixture
def marked_log(tmp_path):
    """4 s of the simulator with markers 1 and 2 set while recording (at samples 250 and 750)."""
    return marked_recording(tmp_path / "walk.csv", "walk", 4.0, seed=1, presses=(250, 750))


def _json(capsys, *argv):
    assert main(["markers", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_markers_are_listed_added_noted_and_removed_beside_the_log(marked_log, capsys):
    log_bytes = marked_log.read_bytes()
    listed = _json(capsys, str(marked_log))
    assert [(m["number"], m["from"]) for m in listed["markers"]] == [(1, "log"), (2, "log")]
    assert listed["markers_file"] is None
    changed = _json(
        capsys,
        str(marked_log),
        "--add",
        "0.5=heel strike",
        "--add",
        "3.25",
        "--note",
        "2=turn",
        "--remove",
        "1",
    )
    assert [(m["number"], m["time_s"], m["note"], m["from"]) for m in changed["markers"]] == [
        (3, 0.5, "heel strike", "added"),
        (2, pytest.approx(3.004, abs=0.01), "turn", "log"),
        (4, 3.25, "", "added"),
    ]
    assert changed["markers_file"] == str(sidecar_path(marked_log))
    assert marked_log.read_bytes() == log_bytes  # the log is never rewritten
    block = open_log(marked_log).read_all()
    assert [(m.number, m.note) for m in log_markers(block, marked_log)[0]] == [
        (3, "heel strike"),
        (2, "turn"),
        (4, ""),
    ]
    assert main(["markers", str(marked_log)]) == 0  # the text view
    text = capsys.readouterr().out
    assert (
        "walk.csv: 3 markers" in text
        and "  3 at 0.500 s  heel strike  (added)" in text
        and "  2 at 3.00" in text
    )


def test_events_are_imported_from_a_csv_with_their_notes(marked_log, tmp_path, capsys):
    events = tmp_path / "video-events.csv"
    events.write_text('time_s,note\n1.0,foot down\n\n2.5,"turn, left"\n')
    changed = _json(capsys, str(marked_log), "--import", str(events))
    assert [(m["time_s"], m["note"]) for m in changed["markers"] if m["from"] == "added"] == [
        (1.0, "foot down"),
        (2.5, "turn, left"),
    ]


@pytest.mark.parametrize(
    "argv, problem",
    [
        (["--add", "9.5"], "--add: 9.5 s is outside the log (0.004–4.000 s)"),
        (["--add", "soon=x"], "--add: 'soon' is not a time in seconds"),
        (["--note", "7=x"], "--note: the log shows no marker 7"),
        (["--note", "1"], "--note: '1' is not NUMBER=TEXT"),
        (["--remove", "one"], "--remove: 'one' is not a marker number"),
    ],
)
def test_a_wrong_change_is_named_and_nothing_is_written(marked_log, capsys, argv, problem):
    assert main(["markers", str(marked_log), "--add", "1.0=kept back", *argv]) == 2
    assert problem in capsys.readouterr().err
    assert not sidecar_path(marked_log).exists()  # the good change before it was not written either


def test_a_bad_events_file_is_named_with_its_line(marked_log, tmp_path, capsys):
    events = tmp_path / "events.csv"
    events.write_text("time_s,note\n1.0,ok\nlater,bad\n")
    assert main(["markers", str(marked_log), "--import", str(events)]) == 2
    assert f"{events}:3: time: 'later' is not a time in seconds" in capsys.readouterr().err
    assert not sidecar_path(marked_log).exists()


def test_a_damaged_markers_file_is_listed_around_and_never_changed(marked_log, capsys):
    sidecar_path(marked_log).write_text("{}")
    listed = _json(capsys, str(marked_log))
    assert [m["number"] for m in listed["markers"]] == [
        1,
        2,
    ] and "not an imuscope markers file" in listed["problem"]
    assert main(["markers", str(marked_log), "--add", "1.0"]) == 2
    assert (
        "mend or remove it" in capsys.readouterr().err
        and sidecar_path(marked_log).read_text() == "{}"
    )
