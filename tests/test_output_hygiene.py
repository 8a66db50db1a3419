"""What imuscope writes for people: printed text without terminal escapes, CSV text a spreadsheet
will not run, SIGTERM ending a command as Ctrl+C does (outputs flushed and closed, no partial
file left)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from imuscope.app.commands.score import _csv_value
from imuscope.core.logs import CsvV1Writer, open_log
from imuscope.core.files.safe_text import csv_text_cell, printable
from imuscope.core.simulator import simulate

REPO = Path(__file__).resolve().parents[1]
ESCAPES = (
    "\x1b[2J\x1b]0;owned\x07\x1b]8;;http://evil/\x1b\\link\x1b]8;;\x1b\\\x9b31m\u202e\x07\x08\r"
)


def _imuscope(*argv, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "app", *argv],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
        **kwargs,
    )


# --- printed text --------------------------------------------------------------------------------
def test_printable_takes_out_escape_sequences_whole_and_every_control_character():
    assert printable("a\x1b[31mb\x1b]0;title\x07c\x9b2Jd\r\x00e\u202ef\tg\nh") == "abcdef\tg\nh"
    assert printable(ESCAPES) == "link"
    assert printable("plain text, accents é and ° stay") == "plain text, accents é and ° stay"
    assert printable("\x1b") == "" and printable("unterminated \x1b]0;title") == "unterminated "


def test_info_and_markers_print_a_headers_and_a_notes_escapes_harmless(tmp_path):
    log = tmp_path / "walk.csv"
    with CsvV1Writer(
        log, {"device": "PhidgetSpatial 3/3/3 1056", "operator": f"Ann{ESCAPES}"}
    ) as writer:
        writer.write(simulate("rotate", duration_s=1.0, seed=1))
    added = _imuscope("markers", str(log), "--add", f"0.5=turn{ESCAPES}")
    assert added.returncode == 0, added.stderr
    for argv in (
        ("info", str(log)),
        ("markers", str(log)),
        ("info", str(tmp_path / f"missing{ESCAPES}.csv")),
    ):
        result = _imuscope(*argv)
        printed = result.stdout + result.stderr
        assert not any(c in printed for c in "\x1b\x9b\x07\x08\r\u202e"), (argv, printed)
        assert "owned" not in printed and "evil" not in printed
    assert (
        "Annlink" in _imuscope("info", str(log)).stdout
        and "turnlink" in _imuscope("markers", str(log)).stdout
    )
    assert "missinglink.csv" in result.stderr and result.returncode == 2


def test_json_output_keeps_the_text_as_it_is_escaped():
    """--json is for programs: its encoder writes control characters as \\u escapes, kept."""
    import json

    from imuscope.app.terminal import PrintableStream

    class Sink:
        text = ""

        def write(self, s):
            Sink.text += s

    stream = PrintableStream(Sink())
    json.dump({"note": "a\x1b[31mb"}, stream)
    assert json.loads(Sink.text) == {"note": "a\x1b[31mb"}


# --- CSV cells ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text", ['=HYPERLINK("http://evil")', "+1+cmd", "-2+3", "@SUM(A1)", "\t=1", "\r=1"]
)
def test_a_text_cell_that_a_spreadsheet_would_run_is_written_as_text(text):
    assert csv_text_cell(text) == "'" + text and csv_text_cell("walk.csv") == "walk.csv"


def test_numbers_stay_numbers_in_a_csv_negative_ones_too():
    assert _csv_value(-1.25) == -1.25 and _csv_value(-3) == -3 and _csv_value("-3") == "'-3"


def test_score_csv_writes_a_log_named_like_a_formula_as_text(tmp_path):
    block = simulate("figure8", duration_s=20.0, seed=1)
    for name in ("=1+2.csv", "@cmd.csv"):
        with CsvV1Writer(
            tmp_path / name, {"device": "PhidgetSpatial 3/3/3 1056"}, truth=True
        ) as writer:
            writer.write(block)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "score",
            "=1+2.csv",
            "@cmd.csv",
            "--engines",
            "seed",
            "--csv",
            "scores.csv",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader((tmp_path / "scores.csv").open()))
    assert [row["log"] for row in rows] == ["'=1+2.csv", "'@cmd.csv"]
    assert all(float(row["total_rmse_deg"]) >= 0 for row in rows)  # the figures are still numbers


def test_a_logs_text_column_is_written_safe_and_its_numbers_as_numbers(tmp_path):
    block = simulate("rotate", duration_s=0.02, seed=1)
    n = len(block)
    block.extra["label"] = np.array(["=cmd|' /C calc'!A0"] + ["-still"] * (n - 1), dtype=object)
    block.extra["offset"] = np.full(n, -1.5)
    with CsvV1Writer(tmp_path / "x.csv", {"device": "d"}) as writer:
        writer.write(block)
    lines = [
        line for line in (tmp_path / "x.csv").read_text().splitlines() if not line.startswith("#")
    ]
    header, first, second = lines[0].split(","), lines[1].split(","), lines[2].split(",")
    assert (
        first[header.index("label")] == "'=cmd|' /C calc'!A0"
        and second[header.index("label")] == "'-still"
    )
    assert first[header.index("offset")] == "-1.5"


# --- SIGTERM --------------------------------------------------------------------------------------
def test_sigterm_stops_a_recording_as_ctrl_c_does_with_the_log_complete(tmp_path):
    log = tmp_path / "long.csv.gz"
    record = subprocess.Popen(
        [sys.executable, "-m", "app", "record", str(log), "--seconds", "60", "--realtime"],
        cwd=REPO,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (log.exists() and log.stat().st_size > 2000):
        time.sleep(0.1)
    time.sleep(0.5)
    record.send_signal(signal.SIGTERM)
    assert record.wait(timeout=30) == 128 + signal.SIGTERM
    stderr = record.stderr.read()
    assert "(interrupted)" in stderr and "Traceback" not in stderr
    block = open_log(log).read_all()  # the gzip stream closed: every line readable to the end
    said = int(stderr.split(f"{log}: ")[1].split(" samples")[0])
    assert len(block) == said > 100 and np.allclose(np.diff(block.time_s), 0.004)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_stopping_signal_during_convert_leaves_no_partial_file(tmp_path, signum):
    """The signal arrives while the output is being written (sent by the writer itself, so the
    moment is certain): exit 128 + the signal, no output, no ``.partial-*``."""
    source = tmp_path / "in.csv"
    with CsvV1Writer(source, {"device": "d"}) as writer:
        writer.write(simulate("rotate", duration_s=2.0, seed=1))
    script = (
        "import os, signal, sys\n"
        "from imuscope.core.logs import csv_v1_writer\n"
        "real = csv_v1_writer.CsvV1Writer.write\n"
        "def write(self, block):\n"
        "    real(self, block)\n"
        f"    os.kill(os.getpid(), {int(signum)})\n"
        "csv_v1_writer.CsvV1Writer.write = write\n"
        "from imuscope.app.cli import main\n"
        f"sys.exit(main(['convert', {str(source)!r}, {str(tmp_path / 'out.csv.gz')!r}]))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    assert result.returncode == 128 + signum, result.stderr
    assert (
        sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]
        and "Traceback" not in result.stderr
    )
