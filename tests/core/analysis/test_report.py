"""``imuscope report``: a log as one self-contained HTML page (``imuscope.core.analysis.report``, ``imuscope.core.analysis.svg_chart``)."""

from __future__ import annotations

import re
from html.parser import HTMLParser

import numpy as np
import pytest

from imuscope.app.cli import main
from imuscope.core.fusion import ENGINES
from imuscope.core.logs import CsvV1Writer
from imuscope.core.motion.pipeline import process_block
from imuscope.core.simulator import simulate
from imuscope.core.analysis.svg_chart import Series, line_chart, nice_ticks, xy_chart
from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory


class Elements(HTMLParser):
    """Every start tag with its attributes, and the text, of a page; fails on nothing (lenient)."""

    def __init__(self, text: str):
        super().__init__()
        self.tags, self.text = [], []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


@pytest.mark.parametrize(
    "low, high", [(0.0, 1.0), (-3.7, 12.2), (1e-4, 3e-4), (-500.0, 650.0), (41.9, 42.0), (5.0, 5.0)]
)
def test_ticks_are_round_and_cover_the_range(low, high):
    ticks = nice_ticks(low, high, 5)
    steps = np.diff(ticks)
    assert 2 <= len(ticks) <= 12 and np.allclose(steps, steps[0])
    mantissa = steps[0] / 10 ** np.floor(np.log10(steps[0]))
    assert any(np.isclose(mantissa, m) for m in (1, 2, 5))
    assert ticks[0] >= min(low, high) - 0.5 - 1e-12 and ticks[-1] <= max(low, high) + 0.5 + 1e-12


def _path_points(svg: str) -> list[np.ndarray]:
    return [
        np.array(
            [[float(v) for v in p.split(",")] for p in re.findall(r"[ML]([-\d.]+,[-\d.]+)", d)]
        )
        for d in re.findall(r'<path d="([^"]+)"', svg)
    ]


def test_a_line_chart_keeps_peaks_and_breaks_at_gaps():
    t = np.arange(100_000) * 0.004
    values = np.sin(t)
    values[51_234] = 25.0  # one spike among 100 000 samples: 2 points a pixel column keep it
    values[70_000:70_500] = np.nan  # a gap
    svg = line_chart(t, [Series("x", values, "#e8514a")], "Spike", "g")
    runs = _path_points(svg)
    assert len(runs) == 2  # the gap breaks the line
    points = np.vstack(runs)
    assert len(points) <= 2 * 680 + 4  # reduced to the chart's width
    highest = points[np.argmin(points[:, 1])]  # y grows downwards
    spike_x = 64 + 51_234 / 99_999 * 680
    assert (
        abs(highest[0] - spike_x) < 2 and highest[1] < 40
    )  # the spike, at the top of the plot area
    rest = points[np.abs(points[:, 0] - spike_x) > 2]
    assert rest[:, 1].min() > 150  # the sine's ±1 stays far below it


def test_a_map_has_equal_scales_and_marks_start_and_end():
    east = np.r_[np.linspace(0, 1, 50), np.ones(50), np.linspace(1, 0, 50)]
    north = np.r_[np.zeros(50), np.linspace(0, 2, 50), np.full(50, 2.0)]
    svg = xy_chart(east, north, "Map")
    points = _path_points(svg)[0]
    width, height = np.ptp(points[:, 0]), np.ptp(points[:, 1])
    assert height / width == pytest.approx(2.0, rel=0.01)  # 1 m east is as long as 1 m north
    assert svg.count("<circle") == 2 and "<title>start</title>" in svg


def _log(path, header=None, seconds=20.0, scenario="figure8"):
    with CsvV1Writer(path, {"device": "PhidgetSpatial 3/3/3 1056", **(header or {})}) as writer:
        writer.write(simulate(scenario, duration_s=seconds, seed=5))
    return path


def test_the_report_of_a_log_with_a_reference(tmp_path, capsys):
    log = _log(tmp_path / "figure8.csv", {"serial": "SIM-1056"})
    out = tmp_path / "reports" / "figure8.html"
    assert main(["report", str(log), "--out", str(out)]) == 0
    assert "report of" in capsys.readouterr().err
    page = out.read_text()
    parsed = Elements(page)
    svgs = [attrs for tag, attrs in parsed.tags if tag == "svg"]
    assert (
        len(svgs) == 8
    )  # map, accelerometer, gyroscope, attitude, velocity, position, its 2σ, attitude error
    block = simulate("figure8", duration_s=20.0, seed=5)
    results = process_block(
        block, engine="ins", offline=True
    )  # the auto default runs the INS on it
    expected = describe_trajectory(
        summarise_trajectory(results.time_s, results.pos_m, results.vel_mps)
    )
    text = " ".join(parsed.text)
    assert expected in text  # the trajectory line, from the same processing
    assert "engine ins, offline" in text and "5,000 over 19.996 s" in text  # the auto default…
    assert "Detector chosen for this log" in text and "hand-held with rests" in text  # … and why
    assert "Position uncertainty (2σ" in text
    assert all(f"<tr><th>{name}</th>" in page for name in ENGINES)  # a row for every engine
    assert page.count('class="n best"') >= 5  # the best of each error column
    assert "reference" in page and "stroke-dasharray" in page  # the reference path, dashed


def test_nothing_from_the_file_reaches_the_page_unescaped(tmp_path):
    log = _log(
        tmp_path / "<b>odd&.csv",
        {"note": "<script>alert('x')</script>"},
        seconds=3.0,
        scenario="rest",
    )
    out = tmp_path / "r.html"
    assert main(["report", str(log), "--out", str(out), "--no-scores"]) == 0
    page = out.read_text()
    assert "<script>" not in page and "<b>" not in page
    assert "&lt;script&gt;" in page and "&lt;b&gt;odd&amp;.csv" in page
    assert "Every engine on this log" not in page  # --no-scores


def test_a_report_of_nothing_usable_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("nothing\n")
    assert main(["report", str(bad), "--out", str(tmp_path / "r.html")]) == 2
    assert str(bad) in capsys.readouterr().err and not (tmp_path / "r.html").exists()
    log = _log(tmp_path / "short.csv", seconds=3.0, scenario="rest")
    assert main(["report", str(log), "--out", str(tmp_path / "r.html"), "--start-s", "50"]) == 2
    assert "needs gyroscope and accelerometer samples" in capsys.readouterr().err
