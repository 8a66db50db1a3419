"""imuscope.core.logs.csvformat: vectorised fixed-point CSV text against Python's own formatting (the oracle)."""

from __future__ import annotations

import io

import numpy as np
import pytest

import imuscope.core.logs.csvformat
from imuscope.core.logs.csvformat import format_rows, iter_rows


@pytest.fixture(autouse=True, params=["vectorised", "few-rows"])
def path(request, monkeypatch):
    """Every test runs through both code paths, whatever the number of rows in the test: numpy
    for many rows, and Python's formatting for a few (a live recorder's small blocks)."""
    monkeypatch.setattr(
        imuscope.core.logs.csvformat, "_SMALL_ROWS", 0 if request.param != "few-rows" else 10**9
    )
    return request.param


def oracle(value: float, decimals: int, negative_zero: bool) -> str:
    """What a cell must read: Python's correctly rounded f-format; NaN/inf empty; without
    ``negative_zero`` a value that rounds to zero carries no sign."""
    if not np.isfinite(value):
        return ""
    text = f"{value:.{decimals}f}"
    if not negative_zero and text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def cells(text: bytes) -> list[list[str]]:
    assert text.endswith(b"\n")
    return [line.split(",") for line in text.decode().split("\n")[:-1]]


def hard_values(rng, n: int) -> np.ndarray:
    """Values that stress rounding: wide magnitudes, both signs, tiny values, exact and
    near ties at several decimal places, integers, -0.0, values up to 1e9, NaN and ±inf."""
    parts = [
        rng.normal(size=n) * 10.0 ** rng.uniform(-12, 9, n),
        rng.uniform(-1, 1, n),
        rng.integers(-(10**9), 10**9, n) / 10.0 ** rng.integers(0, 10, n),  # short decimals
        (rng.integers(-(10**6), 10**6, n) + 0.5)
        / 10.0 ** rng.integers(0, 7, n),  # x.5 at some place
        rng.integers(-(2**20), 2**20, n) / 2.0 ** rng.integers(1, 30, n),  # exact binary ties
        np.nextafter((rng.integers(0, 10**4, n) + 0.5) / 1e3, rng.choice([-np.inf, np.inf], n)),
        rng.choice(
            [
                0.0,
                -0.0,
                -1e-12,
                1e-12,
                -4e-7,
                5e-7,
                -5e-10,
                0.5,
                -0.5,
                1.5,
                2.5,
                1e9,
                -1e9,
                999999999.9999999,
                np.nan,
                np.inf,
                -np.inf,
                0.125,
                -0.0625,
            ],
            n,
        ),
    ]
    values = np.concatenate(parts)
    return values[rng.permutation(len(values))]


@pytest.fixture(scope="module")
def values() -> np.ndarray:
    return hard_values(np.random.default_rng(20240501), 30_000)  # 210 000 values


@pytest.mark.parametrize("negative_zero", [False, True])
def test_every_cell_is_pythons_rounding(values, negative_zero):
    decimals = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    columns = [
        values[j :: len(decimals)][: len(values) // len(decimals)] for j in range(len(decimals))
    ]
    table = cells(format_rows(columns, decimals, negative_zero=negative_zero))
    assert len(table) == len(columns[0])
    for j, (column, d) in enumerate(zip(columns, decimals)):
        got = [row[j] for row in table]
        expected = [oracle(v, d, negative_zero) for v in column.tolist()]
        wrong = [(v, g, e) for v, g, e in zip(column.tolist(), got, expected) if g != e]
        assert not wrong, f"{len(wrong)} cells wrong at {d} decimals, e.g. {wrong[:3]}"


def test_cells_parse_back_to_the_value_rounded(values):
    """float(cell) == round(v, d) (Python's round is correctly rounded too: a second oracle)."""
    finite = values[np.isfinite(values)]
    for d in (3, 6, 9):
        got = [float(c[0]) for c in cells(format_rows([finite], [d]))]
        assert got == [round(v, d) for v in finite.tolist()]


def test_no_negative_zero_by_default_and_printf_zero_on_request():
    column = np.array([-0.0, -1e-12, -0.0004, -0.00049, -0.0006, 0.0])
    assert format_rows([column], [3]) == b"0.000\n0.000\n0.000\n0.000\n-0.001\n0.000\n"
    assert format_rows([column], [3], negative_zero=True) == b"".join(
        ("%.3f\n" % v).encode() for v in column
    )


def test_nan_and_infinity_are_empty_cells_and_rows_keep_their_shape():
    a = np.array([1.0, np.nan, np.inf, -np.inf, 2.0])
    b = np.array([np.nan] * 5)
    assert format_rows([a, b, a], [2, 2, 0]) == b"1.00,,1\n,,\n,,\n,,\n2.00,,2\n"
    assert format_rows([a], [1]) == b"1.0\n\n\n\n2.0\n"
    words = np.array(["nan", "inf", "-inf", "x"])
    assert (
        format_rows([words, a[:4]], [None, 1]) == b"nan,1.0\ninf,\n-inf,\nx,\n"
    )  # text stays text


def test_beyond_int64_falls_back_to_exact_text():
    column = np.array([1e300, -3.5e19, 12.5, 1e-300, 9.3e18])
    for d in (0, 2, 9):
        assert cells(format_rows([column], [d])) == [[oracle(v, d, False)] for v in column.tolist()]


def test_integer_and_bool_columns():
    ints = np.array([0, -1, 7, 123456789012, -9223372036854775808, 9223372036854775807], np.int64)
    big = np.array([0, 1, 18446744073709551615, 5, 6, 7], np.uint64)
    flags = np.array([True, False, True, True, False, False])
    table = cells(format_rows([ints, big, flags, ints.astype(np.int16)], [0, 0, 0, 2]))
    assert [r[0] for r in table] == [str(v) for v in ints.tolist()]
    assert [r[1] for r in table] == [str(v) for v in big.tolist()]
    assert [r[2] for r in table] == ["1", "0", "1", "1", "0", "0"]
    assert [r[3] for r in table] == [f"{v}.00" for v in ints.astype(np.int16).tolist()]


def test_text_columns_verbatim_and_checked():
    numbers = np.array([1.5, -2.25, 3.0])
    text = np.array(["a", "", "ünï"])
    raw = np.array([b"xy", b"z", b""])
    assert (
        format_rows([numbers, text, raw], [1, None, None])
        == "1.5,a,xy\n-2.2,,z\n3.0,ünï,\n".encode()
    )
    with pytest.raises(ValueError, match="break the row"):
        format_rows([np.array(["ok", "a,b"])], [None])
    with pytest.raises(ValueError, match="break the row"):
        format_rows([np.array([b"line\nbreak"])], [None])


def test_chunks_join_to_the_same_text(values):
    columns = [values[:5000], values[5000:10000] * 1e3]
    whole = format_rows(columns, [6, 2], chunk_rows=1 << 20)
    assert b"".join(iter_rows(columns, [6, 2], chunk_rows=7)) == whole
    assert format_rows(columns, [6, 2], chunk_rows=333) == whole


def test_bad_calls_say_what_is_wrong():
    assert format_rows([np.zeros(0), np.zeros(0)], [1, 2]) == b""
    with pytest.raises(ValueError, match="2 columns but 1 decimals"):
        format_rows([np.zeros(3), np.zeros(3)], [1])
    with pytest.raises(ValueError, match=r"column 1 has shape \(4,\)"):
        format_rows([np.zeros(3), np.zeros(4)], [1, 1])
    with pytest.raises(ValueError, match="decimals"):
        format_rows([np.zeros(3)], [-1])
    with pytest.raises(TypeError, match="complex"):
        format_rows([np.zeros(3, complex)], [1])


def test_matches_numpy_savetxt_peer():
    """numpy.savetxt (printf per value) writes the same text for finite values."""
    rng = np.random.default_rng(3)
    data = rng.normal(size=(2000, 4)) * [1e-3, 1.0, 1e3, 1e6]
    peer = io.BytesIO()
    np.savetxt(peer, data, fmt=["%.6f", "%.9f", "%.3f", "%.0f"], delimiter=",")
    ours = format_rows(list(data.T), [6, 9, 3, 0], negative_zero=True)
    assert ours == peer.getvalue()


def test_csv_v1_log_text_is_printf_byte_for_byte():
    """The CSV v1 writer (which uses this module) writes exactly printf's text for every cell."""
    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.samples import SampleBlock

    rng = np.random.default_rng(11)
    n = 3000
    acc, gyro, mag = (
        rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-8, 3, (n, 3)) for _ in range(3)
    )
    acc[::17] = -0.0
    gyro[::13, 1] = -4e-9
    mag[::29] = np.nan
    block = SampleBlock(
        time_s=np.cumsum(rng.random(n)) * 0.004,
        acc_g=acc,
        gyro_dps=gyro,
        mag_gauss=mag,
        gyro_valid=rng.random(n) > 0.2,
    )
    stream = io.StringIO()
    with CsvV1Writer(stream, {"device": "x"}) as writer:
        writer.write(block)
    lines = stream.getvalue().split("\n")
    body = lines[lines.index(",".join(writer.columns)) + 1 : -1]
    assert len(body) == n

    def printf(v, fmt):
        return "" if not np.isfinite(v) else fmt % v

    for i in range(n):
        expected = ["%.6f" % block.time_s[i]]
        expected += [printf(v, "%.6f") for v in acc[i]] + [printf(v, "%.4f") for v in gyro[i]]
        expected += [printf(v, "%.6f") for v in mag[i]]
        expected += ["g" if not block.gyro_valid[i] else ""]
        assert body[i].split(",") == expected


def test_results_csv_columns_and_cells(tmp_path):
    """write_results_csv: interfaces.md's columns then the diagnostics; every cell is the value
    rounded to the column's decimals (Python's round), no negative zero, NaN empty, bools 0/1."""
    from imuscope.core.logs.results import RESULT_COLUMNS, Results
    from imuscope.core.logs.results_csv import write_results_csv

    rng = np.random.default_rng(8)
    n = 700
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    acc = rng.normal(0, 1, (n, 3)) * 10.0 ** rng.integers(-8, 3, (n, 3))
    bias = rng.normal(0, 0.05, (n, 3))
    bias[3] = np.nan
    results = Results(
        np.arange(n) * 0.004 + 1234.5,
        quat,
        acc,
        -acc,
        acc * 1e4,
        rng.random(n) < 0.5,
        {"gyro_bias_dps": bias, "mag_disturbed": rng.random(n) < 0.1, "score": np.arange(n)},
    )
    path = tmp_path / "results.csv"
    assert write_results_csv(results, path) == n
    header, *rows = path.read_text().splitlines()
    assert header.split(",") == list(RESULT_COLUMNS) + [
        "gyro_bias_x_dps",
        "gyro_bias_y_dps",
        "gyro_bias_z_dps",
        "mag_disturbed",
        "score",
    ]
    table = [row.split(",") for row in rows]
    fixed = results.fixed_columns()
    for j, d in enumerate([6, 9, 9, 9, 9] + [6] * 9):
        assert [round(float(r[j]), d) for r in table] == [
            round(v, d) + 0.0 for v in fixed[:, j].tolist()
        ]
    assert not any(cell.startswith("-") and float(cell) == 0 for r in table for cell in r if cell)
    assert [r[14] for r in table] == ["1" if s else "0" for s in results.stationary]
    assert table[3][15:18] == ["", "", ""] and table[4][15] == f"{bias[4, 0]:.6f}"
    assert [r[18] for r in table] == [
        "1" if m else "0" for m in results.diagnostics["mag_disturbed"]
    ]
    assert [r[19] for r in table] == [f"{i}.000000" for i in range(n)]


def test_rows_written_to_a_file_are_the_formatted_rows(tmp_path, values):
    columns = [values, np.roll(values, 1), values > 0]
    decimals = [6, 9, 0]
    with open(tmp_path / "rows.csv", "wb", buffering=0) as out:
        written = imuscope.core.logs.csvformat.write_rows(out, columns, decimals)
    text = (tmp_path / "rows.csv").read_bytes()
    assert text == format_rows(columns, decimals)
    assert written == len(text)


def test_a_full_disk_is_an_error_not_a_short_file(values):
    with open("/dev/full", "wb", buffering=0) as out, pytest.raises(OSError) as caught:
        imuscope.core.logs.csvformat.write_rows(out, [values], [6])
    assert caught.value.errno == 28  # ENOSPC
