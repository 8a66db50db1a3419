"""No command destroys an input or a system file (issue 20 §1).

An output that is one of the command's inputs — the same device and inode, whatever the spelling:
the name itself, ``./name``, ``dir/../name``, a hard link, a symbolic link — is refused with exit 2
before anything runs, and the input stays byte for byte. A FIFO or a device at an output's name
is written into and stays what it was; a folder there is refused. An existing recording is kept
unless ``--overwrite``.
"""

from __future__ import annotations

import contextlib
import io
import os
import stat
import threading
from pathlib import Path

import pytest

from imuscope.app.cli import main
from imuscope.core.logs import open_log, write_log
from imuscope.core.simulator import simulate


def run(*argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main([str(a) for a in argv])
    return status, err.getvalue()


@pytest.fixture(scope="module")
def walk_block():
    return simulate("walk", duration_s=8.0, seed=5)


@pytest.fixture
def log(tmp_path, walk_block) -> Path:
    path = tmp_path / "in.csv"
    write_log(path, walk_block, {"device": "PhidgetSpatial 3/3/3 1056"})
    return path


def spellings(log: Path) -> dict[str, Path]:
    """Other names of the same file: the path through a folder and back, a hard link, a symlink."""
    (log.parent / "sub").mkdir(exist_ok=True)
    hard, soft = log.parent / "hard.csv", log.parent / "soft.csv"
    if not hard.exists():
        os.link(log, hard)
    if not soft.exists():
        soft.symlink_to(log.name)
    return {
        "same": log,
        "dotted": log.parent / "sub" / ".." / log.name,
        "hard link": hard,
        "symlink": soft,
    }


COMMANDS = {
    "process --out": lambda log, out: ["process", log, "--out", out],
    "report --out": lambda log, out: ["report", log, "--out", out, "--no-scores"],
    "score --csv": lambda log, out: ["score", log, "--engines", "seed", "--csv", out],
    "spectrum --csv": lambda log, out: ["spectrum", log, "--csv", out],
    "convert": lambda log, out: ["convert", log, out, "--start-s", "1", "--stop-s", "2"],
    "calibrate --out": lambda log, out: ["calibrate", "gyro", log, "--out", out],
}


@pytest.mark.parametrize("spelling", ["same", "dotted", "hard link", "symlink"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_an_output_that_is_an_input_is_refused_and_the_input_kept(log, command, spelling):
    before = log.read_bytes()
    target = spellings(log)[spelling]
    if spelling == "same":
        target = Path(os.path.relpath(log))  # a relative spelling of it
    status, stderr = run(*COMMANDS[command](log, target))
    assert status == 2, stderr
    assert "is an input" in stderr and str(target) in stderr
    assert log.read_bytes() == before, "the input was changed"
    assert len(open_log(log).read_all()) == 2000


def test_derived_outputs_are_checked_too(tmp_path, log):
    before = log.read_bytes()
    strides = (
        tmp_path / "walk-results-strides.csv"
    )  # what --strides writes beside --out walk-results.csv
    os.link(log, strides)
    status, stderr = run("process", strides, "--out", tmp_path / "walk-results.csv", "--strides")
    assert status == 2 and "--strides" in stderr
    events = tmp_path / "in.csv.markers.json"  # the markers file is where --import reads from
    events.write_text("time_s,note\n1.0,start\n")
    status, stderr = run("markers", log, "--import", events)
    assert status == 2 and "the markers file" in stderr
    assert events.read_text() == "time_s,note\n1.0,start\n" and log.read_bytes() == before


def test_a_folder_run_does_not_write_onto_a_log_of_the_folder(tmp_path, log):
    before = log.read_bytes()
    status, stderr = run("score", tmp_path, "--engines", "seed", "--csv", log)
    assert status == 2 and "is an input" in stderr
    assert log.read_bytes() == before
    # a results file beside the logs that is not a log is no input: written as asked
    status, stderr = run("score", tmp_path, "--engines", "seed", "--csv", tmp_path / "scores.csv")
    assert status == 0, stderr
    assert (tmp_path / "scores.csv").read_text().startswith("log,engine,")


def test_a_fifo_output_is_written_into_and_stays_a_fifo(tmp_path, log):
    fifo = tmp_path / "results.fifo"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    status, stderr = run("process", log, "--out", fifo)
    reader.join(30)
    assert status == 0, stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode), "the FIFO was replaced by a file"
    assert received and received[0].startswith(b"time_s,qw,") and received[0].count(b"\n") == 2001
    assert not list(tmp_path.glob("*.part")) and not list(tmp_path.glob(".partial-*"))


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
@pytest.mark.parametrize(
    "command", ["process --out", "report --out", "score --csv", "convert", "calibrate --out"]
)
def test_a_device_output_stays_a_device_even_for_root(tmp_path, log, command):
    """A node of the null device (major 1, minor 3: what /dev/null is) made here, so a failure
    could never take this machine's /dev/null."""
    node = tmp_path / "null.csv"
    os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    status, stderr = run(*COMMANDS[command](log, node))
    assert status in (0, 3), stderr
    info = os.stat(node)
    assert stat.S_ISCHR(info.st_mode) and info.st_rdev == os.makedev(1, 3), (
        "the device node was replaced"
    )
    assert {p.name for p in tmp_path.iterdir()} == {"in.csv", "null.csv"}, (
        "a partial file stayed behind"
    )


@pytest.mark.parametrize(
    "command", ["process --out", "report --out", "score --csv", "spectrum --csv", "convert"]
)
def test_a_folder_where_a_file_goes_is_refused_by_name(tmp_path, log, command):
    folder = tmp_path / "results.csv"
    folder.mkdir()
    status, stderr = run(*COMMANDS[command](log, folder))
    assert status == 2 and f"{folder}: is a folder" in stderr and "Traceback" not in stderr


def test_record_keeps_an_existing_log_unless_told_to_overwrite(tmp_path, log):
    before = log.read_bytes()
    status, stderr = run("record", log, "--seconds", "1")
    assert status == 2 and "--overwrite" in stderr and log.read_bytes() == before
    status, stderr = run("record", log, "--seconds", "1", "--overwrite")
    assert status == 0, stderr
    assert len(open_log(log).read_all()) == 250  # 1 s of the simulator at 4 ms: the new recording


def test_a_replug_never_continues_into_an_existing_file(tmp_path, walk_block):
    from imuscope.core.session.recorder import Recorder

    kept = tmp_path / "session-2.csv"
    kept.write_text("someone's recording\n")
    recorder = Recorder(
        tmp_path / "session.csv", {"device": "sim"}, new_file_on_reconnect=True, fsync=False
    )
    recorder.on_block(walk_block.take(slice(0, 500)))
    recorder.drain()
    recorder.continue_in_new_file({"device": "sim"}, "replugged")
    recorder.on_block(walk_block.take(slice(500, 1000)))
    recorder.close()
    assert kept.read_text() == "someone's recording\n"
    assert recorder.paths == [tmp_path / "session.csv", tmp_path / "session-3.csv"]
    assert len(open_log(recorder.paths[1]).read_all()) == 500


def test_an_export_names_the_log_it_comes_from_and_is_refused_onto_it(tmp_path, log):
    """What the window's exports use (imuscope.core.files.outputs.replace_when_complete with inputs)."""
    from imuscope.core.files.outputs import OutputIsInput, replace_when_complete

    before = log.read_bytes()
    with pytest.raises(OutputIsInput, match="is an input"):
        replace_when_complete(
            spellings(log)["symlink"], lambda partial: partial.write_text("results"), inputs=[log]
        )
    assert log.read_bytes() == before
    assert (
        replace_when_complete(
            tmp_path / "other.csv",
            lambda partial: partial.write_text("results") and 7,
            inputs=[log],
        )
        == 7
    )
