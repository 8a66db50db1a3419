"""``imuscope info`` (what a log holds) and ``imuscope convert`` (any log as a CSV v1 log that
replays and processes like the source)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.logs import CsvV1Writer, open_log
from imuscope.core.motion.pipeline import process_block
from imuscope.core.simulator import simulate
from tests.support.data import need

SOURCES = [
    "broad/14_undisturbed_slow_translation_with_breaks_B.mat",
    "xio-gait/short_walk.csv",
    "xio-fusion/sensor_data.csv",
    "vqf/imu_data.npz",
]


@pytest.mark.parametrize("relative", SOURCES)
def test_a_converted_log_holds_the_sources_samples_and_processes_alike(relative, tmp_path, capsys):
    source = need(relative)
    out = tmp_path / "converted.csv"
    assert main(["convert", str(source), str(out)]) == 0
    assert f"{out}: " in capsys.readouterr().err
    original, converted = open_log(source), open_log(out)
    a, b = original.read_all(), converted.read_all()
    assert converted.format == "csv-v1" and len(b) == len(a)
    np.testing.assert_allclose(
        b.time_s, a.time_s, rtol=0, atol=5.1e-7
    )  # the log keeps time to the µs
    # to the log format's resolution: acc 1 µg, gyro 1e-4 °/s, compass 1 µG (half a unit either way)
    for name, unit in (("acc_g", 1e-6), ("gyro_dps", 1e-4), ("mag_gauss", 1e-6)):
        np.testing.assert_allclose(
            getattr(b, name), getattr(a, name), rtol=0, atol=0.51 * unit, err_msg=name
        )
    assert np.array_equal(b.mag_valid, a.mag_valid)
    assert (b.true_quat is None) == (a.true_quat is None)
    if a.true_quat is not None:
        np.testing.assert_allclose(b.true_quat, a.true_quat, rtol=0, atol=0.51e-8)
    assert converted.header["converted_from"] == source.name
    assert converted.header["source_format"] == original.header.get(
        "source_format", original.format
    )
    # the pipeline sees the same log: the attitude at the end agrees
    end_a, end_b = process_block(a).quat[-1], process_block(b).quat[-1]
    assert abs(float(np.dot(end_a, end_b))) > np.cos(np.deg2rad(0.05) / 2)


def test_a_stretch_is_cut_out_and_says_so(tmp_path):
    source = need(SOURCES[0])
    out = tmp_path / "stretch.csv.gz"
    assert main(["convert", str(source), str(out), "--start-s", "10", "--stop-s", "40"]) == 0
    expected = open_log(source).read_all().slice_time(10.0, 40.0)
    got = open_log(out)
    assert len(got.read_all()) == len(expected) and got.header["cut_range_s"] == "10.0 to 40.0"
    np.testing.assert_allclose(got.read_all().time_s, expected.time_s, rtol=0, atol=5.1e-7)


def test_a_long_csv_log_streams_through_unchanged(tmp_path, monkeypatch):
    import imuscope.app.commands.convert as convert

    monkeypatch.setattr(convert, "CHUNK_SAMPLES", 997)  # many chunks, none aligned with anything
    block = simulate("walk", duration_s=30.0, seed=7)
    source = tmp_path / "walk.csv"
    with CsvV1Writer(
        source, {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056"}
    ) as writer:
        writer.write(block)
    out = tmp_path / "again.csv"
    assert main(["convert", str(source), str(out), "--start-s", "3.5", "--stop-s", "21"]) == 0
    a, b = open_log(source).read_all().slice_time(3.5, 21.0), open_log(out).read_all()
    for name in ("time_s", "acc_g", "gyro_dps", "mag_gauss", "true_quat", "true_pos_m"):
        np.testing.assert_array_equal(
            getattr(b, name), getattr(a, name), err_msg=name
        )  # CSV to CSV: exact
    assert open_log(out).header["serial"] == "SIM-1056"


def test_what_cannot_be_converted_is_refused_and_leaves_no_file(tmp_path, capsys):
    block = simulate("rest", duration_s=2.0, seed=1)
    source = tmp_path / "rest.csv"
    with CsvV1Writer(source, {"device": "PhidgetSpatial 3/3/3 1056"}) as writer:
        writer.write(block)
    assert main(["convert", str(source), str(tmp_path / "out.txt")]) == 2
    assert "name it .csv or .csv.gz" in capsys.readouterr().err
    assert main(["convert", str(source), str(tmp_path / "late.csv"), "--start-s", "50"]) == 2
    assert "no samples from 50.0 s" in capsys.readouterr().err
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("not a log at all\n")
    assert main(["convert", str(garbage), str(tmp_path / "g.csv")]) == 2
    assert str(garbage) in capsys.readouterr().err
    assert main(["convert", str(source), "/dev/full/x.csv"]) == 2
    assert "/dev/full/x.csv: cannot create the folder /dev/full" in capsys.readouterr().err
    assert (
        main(["convert", str(source), str(tmp_path / "rest.csv" / "x.csv")]) == 2
    )  # a file where a folder goes
    assert "cannot create the folder" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "garbage.csv",
        "rest.csv",
    ]  # no partial file left


def test_info_tells_what_each_log_holds(tmp_path, capsys):
    block = simulate("figure8", duration_s=5.0, seed=2)
    block.mag_valid[::10] = False  # compass dropouts: no value, as the 1056 leaves them
    block.mag_gauss[::10] = np.nan
    source = tmp_path / "f8.csv"
    with CsvV1Writer(
        source,
        {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056", "note": "line one\nline two"},
    ) as writer:
        writer.write(block)
    broken = tmp_path / "broken.csv"
    broken.write_text("nothing here\n")
    assert main(["info", str(source), str(broken)]) == 2
    captured = capsys.readouterr()
    assert f"imuscope info: {broken}" in captured.err
    text = captured.out
    assert "format           csv-v1" in text and "1,250 over 4.996 s" in text
    compass = np.count_nonzero(block.mag_valid)  # the simulator's own dropouts and ours
    assert compass < 1125 and f"compass {compass:,} ({100 * compass / 1250:.1f} %)" in text
    assert "reference        attitude and position" in text
    assert "header note: line one line two" in text  # a multi-line value on one line
    assert main(["info", str(source), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)["logs"][0]
    assert facts["samples"] == 1250 and facts["sample_interval_ms"]["median"] == 4.0
    # for scripts: numbers as numbers, snake_case keys all the way down (the header as the log holds it)
    assert facts["valid_readings"]["accelerometer"] == {"count": 1250, "fraction": 1.0}
    assert facts["valid_readings"]["compass"]["count"] == compass
    assert facts["valid_readings"]["compass"]["fraction"] == pytest.approx(compass / 1250)
    assert facts["reference"] == ["attitude", "position"] and facts["marker_list"] == []

    def keys(value):
        if isinstance(value, dict):
            return [k for k, v in value.items() for k in [k, *keys(v)]]
        return [k for v in value for k in keys(v)] if isinstance(value, list) else []

    assert all(
        k.isidentifier() and k == k.lower()
        for k in keys({k: v for k, v in facts.items() if k != "header"})
    )
    assert (
        facts["header"]["note"] == "line one\nline two" and facts["header"]["serial"] == "SIM-1056"
    )
