"""CSV v1 (interfaces.md): write → read round trip, gzip, missing values, flags, bad files."""

from __future__ import annotations

import gzip
import io

import numpy as np
import pytest

from imuscope.core.errors import LogFormatError
from imuscope.core.logs import CsvV1Writer, open_log, read_log
from imuscope.core.logs.csv_v1 import BASE_COLUMNS
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate

HEADER = {
    "device": "PhidgetSpatial 3/3/3 1056",
    "serial": "301234",
    "firmware": 402,
    "data_interval_ms": 4,
    "calibration": {
        "offset_gauss": [0.01, -0.02, 0.03],
        "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    },
    "note": "two words",
}

# The format's resolution (module docstring): half a unit of the last written decimal.
TOL = {
    "time_s": 0.5e-6,
    "acc_g": 0.5e-6,
    "gyro_dps": 0.5e-4,
    "mag_gauss": 0.5e-6,
    "true_quat": 0.5e-8,
    "true_pos_m": 0.5e-6,
}


@pytest.fixture(scope="module")
def sim_block() -> SampleBlock:
    """Figure-8 motion with the 1056's error model: compass dropouts, ground truth."""
    return simulate("figure8", duration_s=6.0, seed=3)


def write(path, block, header=HEADER, **kwargs):
    with CsvV1Writer(path, header, **kwargs) as writer:
        writer.write(block)
    return writer


def assert_same(read: SampleBlock, original: SampleBlock):
    assert len(read) == len(original)
    for name in ("time_s", "acc_g", "gyro_dps", "mag_gauss"):
        a, b = getattr(read, name), getattr(original, name)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        np.testing.assert_allclose(
            a, b, rtol=0, atol=TOL[name] * 1.0001, equal_nan=True, err_msg=name
        )
    for sensor in ("acc", "gyro", "mag"):
        np.testing.assert_array_equal(
            getattr(read, f"{sensor}_valid"), getattr(original, f"{sensor}_valid")
        )


@pytest.mark.parametrize("name", ["log.csv", "log.csv.gz"])
def test_round_trip_keeps_samples_truth_and_header(tmp_path, sim_block, name):
    path = tmp_path / name
    writer = write(path, sim_block)
    assert writer.samples_written == len(sim_block)
    if name.endswith(".gz"):
        assert path.read_bytes()[:2] == b"\x1f\x8b"
        assert writer.bytes_written > path.stat().st_size  # compressed on disk
    else:
        assert writer.bytes_written == path.stat().st_size
    reader = open_log(path)
    assert reader.format == "csv-v1"
    assert reader.warnings == []
    block = reader.read_all()
    assert_same(block, sim_block)
    np.testing.assert_allclose(block.true_quat, sim_block.true_quat, atol=TOL["true_quat"] * 1.0001)
    np.testing.assert_allclose(
        block.true_pos_m, sim_block.true_pos_m, atol=TOL["true_pos_m"] * 1.0001
    )
    np.testing.assert_array_equal(block.moving, sim_block.moving)
    # header values: JSON where they parse as JSON, text otherwise
    assert reader.header["device"] == HEADER["device"]
    assert str(reader.header["serial"]) == "301234"
    assert reader.header["firmware"] == 402
    assert reader.header["calibration"] == HEADER["calibration"]
    assert reader.header["note"] == "two words"


def test_file_looks_like_the_spec(tmp_path, sim_block):
    path = tmp_path / "log.csv"
    write(
        path,
        sim_block[:3],
        header={"device": "PhidgetSpatial 3/3/3 1056", "serial": 301234, "data_interval_ms": 4},
    )
    lines = path.read_text().splitlines()
    assert lines[:4] == [
        "# imuscope log v1",
        "# device: PhidgetSpatial 3/3/3 1056",
        "# serial: 301234",
        "# data_interval_ms: 4",
    ]
    assert lines[4].split(",")[:10] == list(BASE_COLUMNS)
    assert lines[4].split(",")[-1] == "flags"
    assert "true_qw" in lines[4] and "moving" in lines[4]
    assert lines[5].startswith("0.004000,")


def test_empty_cells_are_missing_values(tmp_path):
    text = (
        "# imuscope log v1\n"
        "time_s,acc_x_g,acc_y_g,acc_z_g,gyro_x_dps,gyro_y_dps,gyro_z_dps,mag_x_gauss,mag_y_gauss,mag_z_gauss\n"
        "0.004,0.0012,-0.0031,1.0004,0.05,-0.02,0.11,0.212,-0.031,-0.431\n"
        "0.008,0.0010,-0.0030,1.0001,0.04,-0.03,0.12,,,\n"
        "0.012,,0.0,1.0,0.04,-0.03,0.12,nan,NaN,0.4\n"
    )
    path = tmp_path / "spec.csv"
    path.write_text(text)
    block = read_log(path)
    assert block.mag_valid.tolist() == [True, False, False]
    assert block.acc_valid.tolist() == [True, True, False]
    assert np.isnan(block.mag_gauss[1]).all()
    assert block.acc_g[2, 1] == 0.0 and np.isnan(block.acc_g[2, 0])  # present values are kept
    assert block.mag_gauss[0].tolist() == [0.212, -0.031, -0.431]
    assert block.gyro_valid.all()


def test_missing_group_is_nan_and_invalid(tmp_path):
    path = tmp_path / "six_axis.csv"
    path.write_text(
        "# imuscope log v1\ntime_s,gyro_x_dps,gyro_y_dps,gyro_z_dps,acc_x_g,acc_y_g,acc_z_g\n"
        "0.0,1,2,3,0,0,1\n0.004,1,2,3,0,0,1\n"
    )
    block = read_log(path)
    assert not block.has_sensor("mag") and np.isnan(block.mag_gauss).all()
    assert block.gyro_dps[0].tolist() == [1, 2, 3] and block.acc_g[1].tolist() == [0, 0, 1]


def test_saturation_flags_round_trip(tmp_path):
    n = 5
    block = SampleBlock(
        np.arange(n) * 0.004, np.ones((n, 3)) * 5.0, np.ones((n, 3)) * 400.0, np.ones((n, 3)) * 0.3
    )
    block.acc_valid[1] = False  # saturated: value kept, not valid
    block.gyro_valid[1] = block.gyro_valid[3] = False
    block.mag_valid[4] = False
    path = tmp_path / "sat.csv"
    write(path, block)
    rows = path.read_text().splitlines()[-n:]
    assert [row.rsplit(",", 1)[1] for row in rows] == ["", "ag", "", "g", "m"]
    again = read_log(path)
    assert_same(again, block)
    assert again.acc_g[1].tolist() == [5.0, 5.0, 5.0]


def test_extra_columns_kept_and_text_in_them_tolerated(tmp_path):
    path = tmp_path / "extra.csv"
    path.write_text(
        "# imuscope log v1\ntime_s,temperature_c,acc_x_g,acc_y_g,acc_z_g,comment\n"
        "0.0,21.5,0,0,1,hello\n0.004,,0,0,1,3\n"
    )
    reader = open_log(path)
    block = reader.read_all()
    assert block.extra["temperature_c"][0] == 21.5 and np.isnan(block.extra["temperature_c"][1])
    assert np.isnan(block.extra["comment"][0]) and block.extra["comment"][1] == 3
    assert any("comment" in w for w in reader.warnings)


def test_extra_columns_written_from_the_first_block(tmp_path):
    n = 4
    block = SampleBlock(
        np.arange(n) * 0.01,
        np.zeros((n, 3)),
        extra={"temp_c": np.array([20.0, 20.5, np.nan, 21.0])},
    )
    path = tmp_path / "extra.csv"
    write(path, block)
    again = read_log(path)
    np.testing.assert_array_equal(again.extra["temp_c"], block.extra["temp_c"])


def test_streaming_chunks_concatenate_to_read_all(tmp_path, sim_block):
    path = tmp_path / "log.csv"
    write(path, sim_block)
    reader = open_log(path)
    chunks = list(reader.iter_blocks(chunk_samples=333))
    assert max(len(c) for c in chunks) == 333
    assert_same(SampleBlock.concat(chunks), reader.read_all())
    later = list(reader.iter_blocks(chunk_samples=500, start_s=2.0))
    assert later[0].time_s[0] >= 2.0 and later[0].time_s[0] < 2.0 + 0.0041
    assert sum(map(len, later)) == np.count_nonzero(sim_block.time_s >= 2.0 - 1e-9)


def test_equal_timestamps_are_kept(tmp_path):
    path = tmp_path / "zero_dt.csv"
    path.write_text(
        "# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n0.0,0,0,1\n0.0,0,0,1\n0.01,0,0,1\n"
    )
    assert read_log(path).time_s.tolist() == [0.0, 0.0, 0.01]


def test_writes_into_an_open_text_file():
    stream = io.StringIO()
    block = SampleBlock(np.array([0.0, 0.004]), np.zeros((2, 3)))
    with CsvV1Writer(stream, {"device": "x"}) as writer:
        writer.write(block)
    assert not stream.closed  # the caller's file stays the caller's
    assert stream.getvalue().startswith("# imuscope log v1\n# device: x\ntime_s,")


def test_columns_fixed_up_front_leave_a_readable_empty_log(tmp_path):
    path = tmp_path / "empty.csv"
    writer = CsvV1Writer(path, {"device": "x"}, truth=False)
    writer.flush()
    assert len(read_log(path)) == 0  # killed before the first sample: still a valid log
    writer.close()
    writer.close()  # idempotent


def test_flush_makes_rows_readable_while_writing(tmp_path, sim_block):
    for name in ("live.csv", "live.csv.gz"):
        path = tmp_path / name
        writer = CsvV1Writer(path, HEADER, fsync=True)
        writer.write(sim_block[:1000])
        writer.flush()
        assert len(read_log(path)) == 1000  # what a crash right now would leave
        writer.write(sim_block[1000:])
        writer.close()
        assert len(read_log(path)) == len(sim_block)


# --- bad files ----------------------------------------------------------------------------
GOOD_TOP = "# imuscope log v1\n# device: x\ntime_s,acc_x_g,acc_y_g,acc_z_g\n"


def expect_error(tmp_path, text: str | bytes, line: int | None, *words: str, name="bad.csv"):
    path = tmp_path / name
    if isinstance(text, str):
        text = text.encode()
    path.write_bytes(text)
    with pytest.raises(LogFormatError) as info:
        open_log(path).read_all()
    message = str(info.value)
    assert str(path) in message
    if line is not None:
        assert info.value.line == line and f"{path}:{line}:" in message
    for word in words:
        assert word in message
    return info.value


def test_truncated_last_line_is_dropped_with_a_warning(tmp_path):
    path = tmp_path / "killed.csv"
    path.write_text(GOOD_TOP + "0.0,0,0,1\n0.004,0,0,1\n0.008,0.01")
    reader = open_log(path)
    block = reader.read_all()
    assert block.time_s.tolist() == [0.0, 0.004]
    assert (
        len(reader.warnings) == 1
        and "killed.csv:6" in reader.warnings[0]
        and "incomplete" in reader.warnings[0]
    )


def test_truncated_gzip_reads_up_to_the_last_whole_line(tmp_path, sim_block):
    path = tmp_path / "log.csv.gz"
    write(path, sim_block)
    data = path.read_bytes()
    cut = tmp_path / "cut.csv.gz"
    cut.write_bytes(data[: len(data) * 2 // 3])
    reader = open_log(cut)
    block = reader.read_all()
    assert 0 < len(block) < len(sim_block)
    assert_same(block, read_log(path)[: len(block)])
    assert any("gzip" in w for w in reader.warnings)


def test_short_line_in_the_middle_is_an_error(tmp_path):
    expect_error(
        tmp_path, GOOD_TOP + "0.0,0,0,1\n0.004,0,0\n0.008,0,0,1\n", 5, "expected 4 cells", "found 3"
    )


def test_long_line_is_an_error(tmp_path):
    expect_error(tmp_path, GOOD_TOP + "0.0,0,0,1\n0.004,0,0,1,7\n", 5, "found 5")


def test_text_in_a_number_column_names_column_and_value(tmp_path):
    rows = "".join(f"{i * 0.004:.3f},0,0,1\n" for i in range(5000))
    error = expect_error(
        tmp_path, GOOD_TOP + rows + "20.1,0,oops,1\n", 5004, "acc_y_g", "'oops'", "not a number"
    )
    assert error.column == "acc_y_g"


def test_time_going_backwards_names_the_line(tmp_path):
    expect_error(
        tmp_path, GOOD_TOP + "0.0,0,0,1\n0.01,0,0,1\n0.005,0,0,1\n", 6, "backwards", "0.005000"
    )


def test_time_going_backwards_across_chunks(tmp_path):
    rows = "".join(f"{i * 0.004:.3f},0,0,1\n" for i in range(10))
    path = tmp_path / "back.csv"
    path.write_text(GOOD_TOP + rows + "0.001,0,0,1\n")
    with pytest.raises(LogFormatError, match="backwards") as info:
        list(open_log(path).iter_blocks(chunk_samples=10))
    assert info.value.line == 14


@pytest.mark.parametrize("cell,word", [("", "empty"), ("nan", "empty"), ("inf", "infinite")])
def test_time_must_be_a_number(tmp_path, cell, word):
    expect_error(tmp_path, GOOD_TOP + f"0.0,0,0,1\n{cell},0,0,1\n", 5, "time_s", word)


def test_infinite_sensor_value_is_missing_with_a_warning(tmp_path):
    path = tmp_path / "inf.csv"
    path.write_text(GOOD_TOP + "0.0,0,0,1\n0.004,inf,0,1\n0.008,0,-inf,1\n")
    reader = open_log(path)
    block = reader.read_all()
    assert block.acc_valid.tolist() == [True, False, False]
    assert np.isnan(block.acc_g[1, 0]) and block.acc_g[1, 2] == 1.0
    assert any("infinite" in w for w in reader.warnings)


def test_missing_time_column(tmp_path):
    expect_error(tmp_path, "# imuscope log v1\nt,acc_x_g,acc_y_g,acc_z_g\n0,0,0,1\n", 2, "'time_s'")


def test_incomplete_sensor_group(tmp_path):
    expect_error(
        tmp_path, "# imuscope log v1\ntime_s,mag_x_gauss,mag_y_gauss\n0,0,0\n", 2, "mag_z_gauss"
    )


def test_duplicate_column(tmp_path):
    expect_error(tmp_path, "# imuscope log v1\ntime_s,time_s\n0,0\n", 2, "twice")


def test_empty_file(tmp_path):
    expect_error(tmp_path, b"", None, "empty file")


def test_empty_gzip_file(tmp_path):
    expect_error(tmp_path, gzip.compress(b""), None, "empty", name="empty.csv.gz")


def test_metadata_only(tmp_path):
    expect_error(tmp_path, "# imuscope log v1\n# device: x\n", 2, "no column header")


def test_unknown_format(tmp_path):
    expect_error(tmp_path, "hello,world\n1,2\n", 1, "unknown log format", "'hello,world'")


def test_binary_garbage_is_unknown_format(tmp_path):
    expect_error(
        tmp_path,
        bytes(range(256)) * 4,
        None,
        "a binary file that is none of the supported log formats",
    )
    # an image dropped by mistake: said plainly, not as a first "line" of mojibake
    png = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(64)
    expect_error(tmp_path, png, None, "a binary file", name="photo.png")


def test_newer_version_refused(tmp_path):
    expect_error(tmp_path, "# imuscope log v2\ntime_s\n0\n", 1, "v2", "not supported")


def test_corrupt_gzip(tmp_path, sim_block):
    path = tmp_path / "log.csv.gz"
    write(path, sim_block)
    data = bytearray(path.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = bytes(64)
    expect_error(tmp_path, bytes(data), None, "gzip", name="corrupt.csv.gz")


def test_invalid_utf8_is_reported_as_text_at_its_line(tmp_path):
    expect_error(
        tmp_path,
        GOOD_TOP.encode() + b"0.0,0,0,1\n0.004,0,\xff\xfe,1\n",
        5,
        "acc_y_g",
        "not a number",
    )


def test_crlf_blank_and_comment_lines_are_accepted(tmp_path):
    path = tmp_path / "windows.csv"
    path.write_bytes(
        b"# imuscope log v1\r\n# device: x\r\ntime_s,acc_x_g,acc_y_g,acc_z_g\r\n"
        b"0.0,0,0,1\r\n\r\n# reconnected\r\n0.004,0,0,1\r\n"
    )
    assert read_log(path).time_s.tolist() == [0.0, 0.004]


def test_extension_is_not_trusted(tmp_path, sim_block):
    path = tmp_path / "really_a_csv.mat"
    write(path, sim_block[:10])
    reader = open_log(path)
    assert reader.format == "csv-v1" and len(reader.read_all()) == 10


def test_rows_before_a_bad_line_are_streamed_before_the_error(tmp_path):
    rows = "".join(f"{i * 0.004:.3f},0,0,1\n" for i in range(30))
    path = tmp_path / "bad.csv"
    path.write_text(GOOD_TOP + rows + "9,0,0,bad\n" + rows)
    got = []
    with pytest.raises(LogFormatError) as info:
        for block in open_log(path).iter_blocks(chunk_samples=1000):
            got.append(block)
    assert info.value.line == 4 + 30 and sum(map(len, got)) == 30


def test_start_s_seeks_by_bisection_with_exact_line_numbers(tmp_path):
    rows = "".join(f"{i * 0.004:.3f},0,0,1\n" for i in range(60_000))
    path = tmp_path / "long.csv"
    path.write_text(GOOD_TOP + rows + "240.0,0,x,1\n")
    reader = open_log(path)
    assert reader.end_time_s() == pytest.approx(240.0)  # read from the tail, the bad cell unparsed
    blocks = reader.iter_blocks(chunk_samples=1000, start_s=200.0)
    first = next(blocks)
    assert first.time_s[0] == pytest.approx(200.0)
    with pytest.raises(LogFormatError) as info:
        list(blocks)
    assert info.value.line == 4 + 60_000  # counted, not guessed, after the jump
    gz = tmp_path / "long.csv.gz"
    gz.write_bytes(gzip.compress(path.read_bytes()))
    assert next(open_log(gz).iter_blocks(1000, start_s=200.0)).time_s[0] == pytest.approx(200.0)
    assert open_log(gz).end_time_s() is None


def test_writer_turns_infinite_values_into_missing_cells(tmp_path):
    block = SampleBlock(np.array([0.0, 0.004]), np.array([[np.inf, 0, 1], [0, 0, 1]]))
    path = tmp_path / "inf.csv"
    write(path, block)
    assert path.read_text().splitlines()[-2].startswith("0.000000,,0.000000,1.000000,")
    assert read_log(path).acc_valid.tolist() == [False, True]


def test_header_text_with_newlines_and_bad_keys(tmp_path):
    path = tmp_path / "h.csv"
    write(
        path,
        SampleBlock(np.zeros(1)),
        header={"note": "line one\nline two", "empty": "", "none": None},
    )
    header = open_log(path).header
    assert header == {"note": "line one\nline two", "empty": "", "none": None}
    with pytest.raises(ValueError, match="key"):
        CsvV1Writer(io.StringIO(), {"bad:key": 1})


def test_header_json_is_strict_and_written_without_nan(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text(
        '# imuscope log v1\n# a: {"x": NaN}\n# b: {"k": 1, "k": 2}\n# c: [1, 2]\n# d: NaN\ntime_s\n0\n'
    )
    header = open_log(path).header
    assert header == {
        "a": '{"x": NaN}',
        "b": '{"k": 1, "k": 2}',
        "c": [1, 2],
        "d": "NaN",
    }  # not JSON: text
    out = tmp_path / "out.csv"
    write(
        out,
        SampleBlock(np.zeros(1)),
        header={"calibration": {"offset": [np.nan, 1.0, np.float32(2)]}},
    )
    assert open_log(out).header["calibration"] == {"offset": [None, 1.0, 2.0]}
