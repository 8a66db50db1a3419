"""The import dialog's first guesses (imuscope.core.logs.column_guess) and the remembered mappings
(imuscope.app.column_maps): no Qt."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.core.logs.column_guess import (
    guess_layout,
    guess_mapping,
    guess_time_unit,
    split_lines,
)

MAP = {
    "format": "imuscope-column-map",
    "version": 1,
    "delimiter": ",",
    "header_rows": 1,
    "time": {"column": "t", "unit": "s"},
    "gyro": {"columns": ["gx", "gy", "gz"], "unit": "rad/s"},
}


def _rows(n=50, dt=0.01, scale=(9.81, 0.5, 45.0)):
    t = np.arange(n) * dt
    acc = np.tile([0.0, 0.0, scale[0]], (n, 1))
    gyro = np.full((n, 3), scale[1])
    mag = np.tile([scale[2], 0.0, 0.0], (n, 1))
    return t, acc, gyro, mag


@pytest.mark.parametrize(
    "header,layout,expected",
    [
        (
            "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),Accelerometer Y (g),"
            "Accelerometer Z (g)",
            ("w", "a_g"),
            {"gyro": ([1, 2, 3], "deg/s"), "acc": ([4, 5, 6], "g")},
        ),
        (
            "timestamp,ax,ay,az,gx,gy,gz,mx,my,mz",
            ("a", "g", "m"),
            {"acc": ([1, 2, 3], "m/s2"), "gyro": ([4, 5, 6], "rad/s"), "mag": ([7, 8, 9], "uT")},
        ),
        (
            "t;gyr_z;gyr_y;gyr_x;acc_x;acc_y;acc_z",
            ("g", "a"),
            {"gyro": ([3, 2, 1], "rad/s"), "acc": ([4, 5, 6], "m/s2")},
        ),
    ],
)
def test_columns_and_units_are_guessed_from_names_and_values(header, layout, expected):
    """Units from the names where written, else from the values (9.81 at rest: m/s²; 45: µT;
    0.5 at most: rad/s); columns from the names, in x, y, z order whatever the file's order."""
    t, acc, gyro, mag = _rows()
    values = {"a": acc, "a_g": acc / 9.81, "g": gyro, "w": gyro * 57.3, "m": mag}
    delimiter = ";" if ";" in header else ","
    rows = np.column_stack([t, *(values[k] for k in layout)])
    text = header + "\n" + "\n".join(delimiter.join(f"{v:.6g}" for v in row) for row in rows) + "\n"
    found = guess_layout(text)
    assert (found.delimiter, found.header_rows, found.comment) == (delimiter, 1, None)
    guess = guess_mapping(split_lines(text, found))
    assert guess.time == 0 and guess.time_unit == "s"
    assert guess.sensors == expected


@pytest.mark.parametrize(
    "step,unit", [(0.004, "s"), (4.0, "ms"), (4000.0, "us"), (4e6, "ns"), (1e7, "ns")]
)
def test_the_time_unit_is_the_one_that_gives_an_imu_step(step, unit):
    assert guess_time_unit(1e6 + np.arange(100) * step) == unit


def test_comment_lines_and_a_units_row_are_told_apart_from_data():
    text = "// logger v3\n// 2024-05-01\nstamp\tGX\tGY\tGZ\nms\tdps\tdps\tdps\n0\t1\t2\t3\n10\t1\t2\t3\n"
    layout = guess_layout(text)
    assert (layout.delimiter, layout.header_rows, layout.comment) == ("\t", 2, "//")
    lines = split_lines(text, layout)
    assert lines.names == ["stamp", "GX", "GY", "GZ"] and [n for n, _ in lines.data] == [5, 6]
    guess = guess_mapping(lines)
    assert guess.time_unit == "ms" and guess.sensors["gyro"] == ([1, 2, 3], "deg/s")


def test_the_store_keeps_one_mapping_a_header_and_finds_it_through_comment_lines(tmp_path):
    from imuscope.app.column_maps import header_of, load_saved_maps, remember_map, saved_map_for

    store = tmp_path / "column-maps.json"
    log = tmp_path / "a.csv"
    log.write_text("# made today\nt,gx,gy,gz\n0,1,2,3\n0.01,1,2,3\n")
    record = {**MAP, "comment": "#"}
    header = header_of(log.read_text(), record)
    assert header == "t,gx,gy,gz"
    remember_map(header, record, store)
    remember_map(
        header, {**record, "gyro": {**MAP["gyro"], "unit": "deg/s"}}, store
    )  # replaces, not adds
    [entry] = load_saved_maps(store)
    assert entry.record["gyro"]["unit"] == "deg/s"
    other = tmp_path / "b.csv"
    other.write_text("# made yesterday, another comment\nt,gx,gy,gz\n5,1,1,1\n")
    assert saved_map_for(other, store).record == entry.record
    different = tmp_path / "c.csv"
    different.write_text("t,gx,gy,gz,extra\n0,1,2,3,4\n")
    assert saved_map_for(different, store) is None
    assert remember_map(None, {**MAP, "header_rows": 0}, store) is None  # no header: not remembered


def test_a_damaged_store_is_set_aside_and_a_bad_entry_ignored(tmp_path):
    from imuscope.app.column_maps import load_saved_maps

    store = tmp_path / "column-maps.json"
    store.write_text("{not json")
    assert load_saved_maps(store) == []
    assert (tmp_path / "column-maps.json.bad").exists() and not store.exists()
    store.write_text(
        json.dumps(
            {
                "format": "imuscope-saved-column-maps",
                "version": 1,
                "maps": [
                    {"header": "a", "map": {**MAP, "colour": "red"}},
                    {"header": "t,gx,gy,gz", "map": MAP},
                    "junk",
                ],
            }
        )
    )
    assert [e.header for e in load_saved_maps(store)] == ["t,gx,gy,gz"]
