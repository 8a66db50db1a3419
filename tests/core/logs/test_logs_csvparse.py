"""imuscope.core.logs.csvparse: the fast path (numpy's parser after filling empty cells) gives exactly what
Python's own float() gives cell by cell, wherever the empty cells are."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from imuscope.core.logs.csvparse import RowParser
from imuscope.core.logs.textio import LineChunk

CELL = st.one_of(
    st.just(""),
    st.floats(-1e6, 1e6, allow_nan=False).map(lambda v: f"{v:.6f}"),
    st.integers(-999, 999).map(str),
)


@pytest.fixture(scope="module")
def monkeypatch_module():
    """The slow, cell-by-cell path disabled: these numbers must go through numpy's parser."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(RowParser, "_parse_slow", _no_slow_path)
        yield patch


def oracle(lines, ncols, text_last):
    values = np.full((len(lines), ncols), np.nan)
    for row, line in enumerate(lines):
        for j, cell in enumerate(line.split(",")):
            if cell and not (text_last and j == ncols - 1):
                values[row, j] = float(cell)
    return values


def _no_slow_path(self, lines, numbers):
    raise AssertionError("the fast path refused numbers it should read")


@settings(max_examples=150, deadline=None)
@given(data=st.data(), ncols=st.integers(3, 7), text_last=st.booleans())
def test_empty_cells_anywhere_parse_as_nan_and_numbers_as_python_reads_them(
    monkeypatch_module, data, ncols, text_last
):
    rows = data.draw(
        st.lists(st.lists(CELL, min_size=ncols, max_size=ncols), min_size=1, max_size=12)
    )
    if (
        text_last
    ):  # a text column last (CSV v1's flags): empty in every row, or a letter here and there
        letters = data.draw(
            st.lists(st.sampled_from(["", "", "a", "gm"]), min_size=len(rows), max_size=len(rows))
        )
        for row, letter in zip(rows, letters):
            row[-1] = letter
    lines = [",".join(row) for row in rows]
    parser = RowParser(
        "test.csv", [f"c{j}" for j in range(ncols)], text_columns=[ncols - 1] if text_last else []
    )
    parsed = parser.parse(LineChunk(lines, first_line=5))
    np.testing.assert_array_equal(parsed.values, oracle(lines, ncols, text_last))
    assert parsed.line_numbers.tolist() == list(range(5, 5 + len(lines)))
    if text_last:
        flags = [row[-1] for row in rows]
        assert parsed.texts[ncols - 1] == (flags if any(flags) else None)


def test_the_1056s_compass_dropout_rows_keep_their_other_values():
    lines = ["0.004,0.1,0.2,0.3,,,,", "0.008,,0.5,0.6,0.1,0.2,0.3,", ",1,2,3,4,5,6,"]
    parser = RowParser("log.csv", ["t", "a", "b", "c", "x", "y", "z", "flags"], text_columns=[7])
    values = parser.parse(LineChunk(lines, first_line=1)).values
    np.testing.assert_array_equal(values, oracle(lines, 8, True))
    assert np.isnan(values[0, 4:]).all() and values[0, 3] == 0.3 and np.isnan(values[2, 0])
