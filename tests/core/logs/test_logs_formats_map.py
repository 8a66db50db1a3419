"""The column map: any CSV read with the time, axes, units and signs it names; strict keys."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import open_log
from imuscope.core.logs.column_map import parse_column_map
from tests.support.formats import G, Motion, odd_csv

ROOT = Path(__file__).resolve().parents[3]

MAP = {
    "format": "imuscope-column-map",
    "version": 1,
    "delimiter": ";",
    "header_rows": 2,
    "comment": "%",
    "time": {"column": "stamp", "unit": "ms"},
    "gyro": {"columns": ["GY", "GX", "GZ"], "unit": "deg/s", "signs": [1, -1, 1]},
    "acc": {"columns": ["AY", "AX", "AZ"], "unit": "g", "signs": [1, -1, 1]},
    "mag": {"columns": [9, 8, 10], "unit": "nT", "signs": [1, -1, 1]},
    "reference": {"quat": ["qw", "qx", "qy", "qz"], "pos": ["px", "py", "pz"], "pos_unit": "mm"},
}


def test_a_mapped_csv_reads_right(tmp_path):
    motion = Motion()
    path = odd_csv(tmp_path / "odd.csv", motion)
    map_path = tmp_path / "map.json"
    map_path.write_text(json.dumps(MAP))
    reader = open_log(path, column_map=map_path)
    block = reader.read_all()
    t = block.time_s
    np.testing.assert_allclose(block.gyro_dps, np.degrees(motion.gyro_radps(t)), atol=1e-5)
    np.testing.assert_allclose(block.acc_g, motion.acc_mps2(t) / G, atol=1e-6)
    np.testing.assert_allclose(block.mag_gauss, motion.mag_ut(t) / 100, atol=1e-6)
    assert block.has_truth and np.allclose(block.true_pos_m[0], [1.0, 2.0, 0.0])
    assert reader.warnings == []
    # the same map headless, for every command
    for command in (
        ["info", path, "--json"],
        ["convert", path, tmp_path / "v1.csv"],
        ["score", path, "--json"],
        ["process", path, "--out", tmp_path / "r.csv"],
    ):
        run = subprocess.run(
            [sys.executable, "-m", "app", *map(str, command), "--map", str(map_path)],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        assert run.returncode == 0, (command, run.stderr)


def test_a_folder_run_takes_the_csvs_the_map_fits(tmp_path):
    motion = Motion()
    folder = tmp_path / "logs"
    folder.mkdir()
    odd_csv(folder / "a.csv", motion)
    odd_csv(folder / "b.csv", motion)
    (folder / "other.csv").write_text("x,y\n1,2\n")
    map_path = tmp_path / "map.json"
    map_path.write_text(json.dumps(MAP))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "process",
            str(folder),
            "--out",
            str(tmp_path / "out"),
            "--map",
            str(map_path),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert "2 of 2 logs processed" in run.stderr
    assert (
        "skipped other.csv: unknown log format (first line 'x,y'); the column map does not fit it"
        in run.stderr
    )


@pytest.mark.parametrize(
    "change,message",
    [
        ({"colour": "red"}, "unknown key 'colour'"),
        (
            {"gyro": {"columns": ["a", "b", "c"], "unit": "deg/s", "sign": [1, 1, 1]}},
            r"gyro: unknown key 'sign' \(allowed: columns, signs, unit\)",
        ),
        (
            {"gyro": {"columns": ["a", "b"], "unit": "deg/s"}},
            r"gyro.columns: \['a', 'b'\] is not a list of 3 column",
        ),
        (
            {"gyro": {"columns": ["a", "b", "c"], "unit": "rpm"}},
            "gyro.unit: 'rpm' is not one of rad/s, deg/s",
        ),
        ({"time": {"column": "t", "unit": "days"}}, "time.unit: 'days' is not one of s, ms"),
        ({"time": {"column": "t", "unit": "s", "rate_hz": 100}}, "takes no 'column' or 'unit'"),
        ({"time": {"column": "t"}}, "time: needs 'unit'"),
        (
            {"acc": {"columns": ["a", "b", "c"], "unit": "g", "signs": [1, 2, 1]}},
            r"acc.signs\[1\]: 2 is not one of 1, -1",
        ),
        ({"version": 2}, "version: 2 is not one of 1"),
        ({"time": None}, "time: null where a value is needed"),
        ({"time": "t"}, "time: 't' is not an object"),
    ],
)
def test_a_wrong_map_is_refused_with_its_problem(change, message):
    record = {**MAP, **change}
    if change.get("time", 0) is None:
        record["time"] = None
    with pytest.raises(LogFormatError, match=message) as info:
        parse_column_map(record, "my-map.json")
    assert "my-map.json" in str(info.value)


def test_a_map_naming_a_missing_column_says_which(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("t;a;b\n1;2;3\n")
    with pytest.raises(LogFormatError, match="column 'stamp' of the map"):
        open_log(path, column_map=parse_column_map({**MAP, "header_rows": 1}, "m.json"))
