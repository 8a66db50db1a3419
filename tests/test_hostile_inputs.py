"""Every command answers, never a traceback: each `imuscope` command driven over a corpus of
bad inputs (damaged cells, impossible readings, hostile header values, damaged setups and
calibrations, FIFOs, devices, folders) ends with exit 0, 2 or 3, and a refusal (2) names the
file it is about. The corpus is drawn by hypothesis; the commands run in-process (``imuscope.app.cli.main``)
so a traceback surfaces as the exception itself."""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imuscope.app.cli import main
from imuscope.core.logs import write_log
from imuscope.core.simulator import simulate

pytestmark = [
    pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs need a POSIX system"),
    pytest.mark.timeout(120),
]  # a command waiting on a FIFO fails here, not after 5 min

HOSTILE_NUMBERS = [
    "1e308",
    "-1e308",
    "1e999",
    "-1e999",
    "9" * 400,
    "nan",
    "inf",
    "-inf",
    "0",
    "-0",
    "1e-400",
    "x",
    "",
    " ",
    "0x10",
    "1_000",
    "\u00a0",
    "１",
    "--1",
    "1e",
    "true",
    "null",
]
"""Text where a number belongs: beyond a float, infinite, absurd, not a number at all."""
HOSTILE_JSON_VALUES = [
    1e308,
    -1e308,
    0,
    -5,
    "x",
    None,
    True,
    [],
    {},
    [1, 2],
    "1e999",
    10**30,
    1e-300,
]

SHORT_LOG_S = 6.0
_BASE = {}


def base_block():
    """A short simulated recording (gyro, acc, compass, truth), made once."""
    if "block" not in _BASE:
        _BASE["block"] = simulate("mixed", duration_s=SHORT_LOG_S, seed=3)
    return _BASE["block"]


def log_text() -> str:
    if "text" not in _BASE:
        buffer = io.StringIO()
        from imuscope.core.logs import CsvV1Writer

        with CsvV1Writer(
            buffer, {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056"}
        ) as writer:
            writer.write(base_block())
        _BASE["text"] = buffer.getvalue()
    return _BASE["text"]


@st.composite
def damaged_logs(draw):
    """A CSV v1 log's text with some cells, a header value or the times damaged."""
    lines = log_text().split("\n")
    header_end = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    kind = draw(st.sampled_from(["cells", "header", "times", "truncate"]))
    if kind == "cells":
        for _ in range(draw(st.integers(1, 4))):
            row = draw(st.integers(header_end + 1, len(lines) - 2))
            cells = lines[row].split(",")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(HOSTILE_NUMBERS))
            lines[row] = ",".join(cells)
    elif kind == "header":
        key = draw(
            st.sampled_from(["profile", "calibration", "sample_interval_ms", "data_interval_ms"])
        )
        value = draw(st.sampled_from(HOSTILE_JSON_VALUES))
        field = draw(
            st.sampled_from(
                [
                    None,
                    ("gyro_offsets_dps", 3),
                    ("accelerometer", "gain"),
                    ("accelerometer", "offset_g"),
                    ("compass", "matrix"),
                    ("compass_latency_ms", 1),
                    ("zupt", "window_s"),
                ]
            )
        )
        if field is None:
            text = json.dumps(value)
        elif field[1] == 3:
            text = json.dumps({field[0]: [value, 0, 0]})
        elif field[1] == 1:
            text = json.dumps({field[0]: value})
        elif field == ("compass", "matrix"):
            text = json.dumps(
                {
                    "compass": {
                        "offset_gauss": [0, 0, 0],
                        "matrix": [[value, 0, 0], [0, 1, 0], [0, 0, 1]],
                    }
                }
            )
        elif field[0] == "zupt":
            text = json.dumps({"zupt": {field[1]: value}})
        else:
            text = json.dumps(
                {
                    "accelerometer": {
                        "offset_g": [0, 0, 0],
                        "gain": [1, 1, 1],
                        field[1]: [value, 1, 1],
                    }
                }
            )
        text = text.replace("1e999", "1e999").replace(
            '"1e999"', "1e999"
        )  # the bare number, as an attacker types it
        lines.insert(2, f"# {key}: {text}")
    elif kind == "times":
        # duplicated, frozen or jumping time stamps
        how = draw(st.sampled_from(["frozen", "coarse", "jump"]))
        for row in range(header_end + 1, len(lines) - 1):
            cells = lines[row].split(",")
            t = float(cells[0])
            cells[0] = {
                "frozen": "1.000000",
                "coarse": f"{np.floor(t / 0.5) * 0.5:.6f}",
                "jump": f"{t + (1e12 if row > len(lines) // 2 else 0):.6f}",
            }[how]
            lines[row] = ",".join(cells)
    else:
        keep = draw(st.integers(0, len(lines)))
        lines = lines[:keep]
    return "\n".join(lines)


def special_file(folder: Path, kind: str) -> Path:
    """A path in ``folder`` that is no regular file: a FIFO, a folder, /dev/zero, an empty file, binary."""
    path = folder / f"special-{kind}.csv"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    elif kind == "zero":
        path.symlink_to("/dev/zero")
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "binary":
        path.write_bytes(bytes(range(256)) * 8)
    elif kind == "gzip-garbage":
        path.write_bytes(b"\x1f\x8b\x08\x00" + bytes(200))
    return path


def run(argv) -> tuple[int, str]:
    """(exit status, stderr) of ``imuscope ARGV`` in-process; a traceback fails the test here."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse's usage errors
            status = exc.code if isinstance(exc.code, int) else 2
    return status, err.getvalue()


LOG_COMMANDS = [
    lambda log, out: ["info", log],
    lambda log, out: ["info", log, "--json"],
    lambda log, out: ["process", log, "--out", out / "r.csv"],
    lambda log, out: ["score", log, "--engines", "default,seed", "--csv", out / "s.csv"],
    lambda log, out: ["report", log, "--out", out / "r.html", "--no-scores"],
    lambda log, out: ["convert", log, out / "c.csv", "--start-s", "1"],
    lambda log, out: ["markers", log, "--add", "1=x"],
    lambda log, out: ["spectrum", log, "--csv", out / "sp.csv"],
    lambda log, out: ["noise", log],
    lambda log, out: ["calibrate", "gyro", log],
    lambda log, out: ["calibrate", "latency", log],
    lambda log, out: ["calibrate", "accelerometer", log],
    lambda log, out: ["calibrate", "compass", log],
]

FUZZ = settings(
    max_examples=40,
    deadline=None,
    database=None,
    derandomize=True,  # the same corpus every run
    suppress_health_check=[HealthCheck.too_slow],
)


def assert_answered(status: int, stderr: str, about: Path, argv) -> None:
    assert status in (0, 2, 3), f"{argv}: exit {status}\n{stderr}"
    assert "Traceback" not in stderr, f"{argv}:\n{stderr}"
    if status == 2:
        assert about.name in stderr, f"{argv}: the refusal does not name {about.name}:\n{stderr}"


@pytest.mark.parametrize("command", range(len(LOG_COMMANDS)))
@settings(FUZZ, max_examples=20)
@given(text=damaged_logs())
def test_every_command_answers_a_damaged_log(command, text):
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        log = folder / "damaged.csv"
        log.write_text(text, encoding="utf-8")
        argv = LOG_COMMANDS[command](log, folder)
        status, stderr = run(argv)
        assert_answered(status, stderr, log, argv)


@pytest.mark.parametrize("kind", ["fifo", "folder", "zero", "empty", "binary", "gzip-garbage"])
@pytest.mark.parametrize("command", range(len(LOG_COMMANDS)))
def test_every_command_refuses_what_is_no_log(tmp_path, kind, command):
    path = special_file(tmp_path, kind)
    argv = LOG_COMMANDS[command](path, tmp_path)
    status, stderr = run(argv)
    assert status == 2, f"{argv}: exit {status}\n{stderr}"
    assert_answered(status, stderr, path, argv)


@pytest.mark.parametrize("kind", ["fifo", "zero", "folder", "binary", "empty"])
@pytest.mark.parametrize(
    "argv",
    [
        ["process", "LOG", "--out", "OUT/r.csv", "--setup", "BAD"],
        ["score", "LOG", "--engines", "seed", "--setup", "BAD"],
        ["process", "LOG", "--out", "OUT/r.csv", "--profile", "BAD"],
        ["profile", "SIM-1056", "--import", "BAD"],
        ["markers", "LOG", "--import", "BAD"],
    ],
)
def test_a_side_file_that_is_no_file_is_refused(tmp_path, kind, argv):
    log = tmp_path / "good.csv"
    write_log(log, base_block(), {"device": "PhidgetSpatial 3/3/3 1056"})
    bad = special_file(tmp_path, kind)
    argv = [{"LOG": log, "BAD": bad}.get(a, a) for a in argv]
    argv = [str(a).replace("OUT", str(tmp_path)) for a in argv]
    status, stderr = run(argv)
    empty_events = (
        kind == "empty" and argv[0] == "markers"
    )  # no events to import: nothing changes, exit 0
    assert status == (0 if empty_events else 2), f"{argv}: exit {status}\n{stderr}"
    assert_answered(status, stderr, bad, argv)


DAMAGE = [
    "1e999",
    "-1e999",
    "9" * 4000,
    '"a"',
    "null",
    "[]",
    "{}",
    "true",
    "1e308",
    "-1e308",
    "NaN",
    "Infinity",
]
"""JSON text no field of a setup or a calibration accepts (beyond a float, wrong type, absurd)."""


@st.composite
def damaged_json(draw, layout, more=()):
    """A setup or calibration file with one value replaced by a hostile one (the bare JSON text)."""
    value = draw(st.sampled_from(DAMAGE + list(more)))
    return draw(st.sampled_from(layout)).replace("@", value)


SETUPS = [
    '{"imuscope_setup": 1, "engine_params": {"vqf": {"tauMag": @}}}',
    '{"imuscope_setup": 1, "engine_params": {"fusion": {"gain": @}}}',
    '{"imuscope_setup": 1, "zupt_params": {"foot": {"window_s": @}}}',
    '{"imuscope_setup": 1, "zupt": [@]}',  # on/off is true or false, never a list
    '{"imuscope_setup": @}',
]
CALIBRATIONS = [
    '{"offsets_dps": [@, 0, 0]}',
    '{"offset_g": [0, 0, 0], "gain": [@, 1, 1]}',
    '{"latency_samples": @, "latency_ms": 12}',
    '{"offset_gauss": [0, 0, 0], "matrix": [[@, 0, 0], [0, 1, 0], [0, 0, 1]], "field_gauss": 0.5}',
]


@FUZZ
@given(
    text=damaged_json(SETUPS, more=["-5", "0"]),
    command=st.sampled_from(["process", "score", "report"]),
)
def test_a_damaged_setup_is_refused_naming_the_file_and_key(text, command):
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        log, setup = folder / "good.csv", folder / "setup.json"
        write_log(log, base_block(), {"device": "PhidgetSpatial 3/3/3 1056"})
        setup.write_text(text)
        out = {
            "process": ["--out", folder / "r.csv"],
            "report": ["--out", folder / "r.html", "--no-scores"],
            "score": ["--engines", "seed"],
        }[command]
        argv = [command, log, *out, "--setup", setup]
        status, stderr = run(argv)
        assert status == 2, f"{text}: exit {status}\n{stderr}"
        assert_answered(status, stderr, setup, argv)


@FUZZ
@given(text=damaged_json(CALIBRATIONS))
def test_a_damaged_calibration_is_never_imported(text):
    with tempfile.TemporaryDirectory() as folder:
        os.environ["IMUSCOPE_CONFIG_DIR"] = str(
            Path(folder) / "config"
        )  # a fresh profile each example
        calibration = Path(folder) / "cal.json"
        calibration.write_text(text)
        status, stderr = run(["profile", "SIM-1056", "--import", calibration])
        assert status == 2, f"{text}: exit {status}\n{stderr}"
        assert_answered(status, stderr, calibration, text)
        assert not (Path(folder) / "config" / "profiles" / "SIM-1056.json").exists(), "saved anyway"


def test_the_tracebacks_of_the_issue_are_answers_now(tmp_path):
    """issue 20 §4's instances, each a message naming its file or argument and exit 2."""
    block = base_block()
    frozen = tmp_path / "frozen.csv"
    write_log(
        frozen,
        type(block)(**{**block.__dict__, "time_s": np.floor(block.time_s / 0.5) * 0.5}),
        {"device": "PhidgetSpatial 3/3/3 1056"},
    )
    for kind in ("latency", "gyro", "accelerometer"):
        status, stderr = run(["calibrate", kind, frozen])
        assert status == 2 and f"{frozen}: the time stamps do not advance" in stderr, stderr
    good = tmp_path / "good.csv"
    write_log(good, block, {"device": "PhidgetSpatial 3/3/3 1056"})
    (tmp_path / "scores").mkdir()
    status, stderr = run(["score", good, "--engines", "seed", "--csv", tmp_path / "scores"])
    assert status == 2 and f"{tmp_path / 'scores'}: is a folder" in stderr
    status, stderr = run(["profile", "7" * 300])
    assert status == 2 and "300 characters long" in stderr
    damaged = tmp_path / "damaged.csv"
    write_log(damaged, block, {"device": "sim", "profile": {"gyro_offsets_dps": ["x", 0, 0]}})
    for argv in (
        ["process", damaged, "--out", tmp_path / "r.csv"],
        ["score", damaged, "--engines", "seed"],
        ["report", damaged, "--out", tmp_path / "r.html"],
    ):
        status, stderr = run(argv)
        assert (
            status == 2
            and f"{damaged}: header profile.gyro_offsets_dps[0]: 'x' is not a number" in stderr
        ), stderr
