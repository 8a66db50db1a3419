"""What reading a log finds (units that look wrong: imuscope.core.logs.checks) and a trajectory no motion
makes reach the user: the window's banner, the window's report, ``imuscope report``."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from tests.support.formats import G

ROOT = Path(__file__).resolve().parents[1]
MPS2_AS_G = "m/s² read as g"


@pytest.fixture(scope="module")
def mps2_log(tmp_path_factory):
    """A CSV v1 log whose accelerometer column holds m/s² (the header says g): 9.8 g at rest."""
    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.simulator import simulate

    block = simulate("figure8", duration_s=20.0, seed=3)
    path = tmp_path_factory.mktemp("warned") / "mps2.csv"
    with CsvV1Writer(path, {"device": "someone's IMU", "data_interval_ms": 4}) as writer:
        writer.write(replace(block, acc_g=block.acc_g * G))
    return path


def test_the_report_command_lists_the_read_and_trajectory_warnings(mps2_log, tmp_path):
    out = tmp_path / "page.html"
    run = subprocess.run(
        [sys.executable, "-m", "app", "report", str(mps2_log), "--out", str(out), "--no-scores"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    page = out.read_text()
    warnings = page[page.index("<h2>Warnings</h2>") : page.index("<h2>What the log holds</h2>")]
    assert MPS2_AS_G in warnings and "top speed" in warnings  # read, and after processing
    assert str(mps2_log) not in warnings  # said once, in the title, not before every line


def test_a_clean_log_has_no_warnings_section(tmp_path):
    from tests.support.recordings import simulated_log

    log = simulated_log(
        tmp_path / "clean.csv", "figure8", 20.0, seed=3
    )  # the same motion, units right
    out = tmp_path / "page.html"
    run = subprocess.run(
        [sys.executable, "-m", "app", "report", str(log), "--out", str(out), "--no-scores"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert "<h2>Warnings</h2>" not in out.read_text()


@pytest.mark.gui
def test_the_window_warns_in_its_banner_and_in_its_report(replay, mps2_log, tmp_path):
    from imuscope.app.gui.workers import ReportJob

    window = replay(str(mps2_log))
    loaded = window.loaded
    assert any(MPS2_AS_G in w for w in loaded.read_warnings)
    assert any("top speed" in w for w in loaded.warnings())  # after processing
    text = window.banner.text()
    assert window.banner.kind == "warning" and MPS2_AS_G in text and "top speed" in text
    assert f"Warnings on {mps2_log.name}" in text and str(mps2_log.parent) not in text
    out = tmp_path / "window-report.html"
    job = ReportJob(loaded, "as shown", out, engines=[loaded.engine])
    job.work()  # what File → Save report… runs in the background
    page = out.read_text()
    assert (
        MPS2_AS_G in page
        and "top speed" in page
        and page.index("Warnings") < page.index("What the log holds")
    )


@pytest.mark.gui
def test_a_log_without_warnings_leaves_the_banner_alone(replay, tmp_path):
    from tests.support.recordings import simulated_log

    log = simulated_log(tmp_path / "clean.csv", "figure8", 20.0, seed=3)
    window = replay(str(log))
    assert window.loaded.warnings() == []
    assert window.banner.kind != "warning" or not window.banner.isVisible()


@pytest.mark.parametrize("scenario", ["figure8", "walk", "mixed"])
def test_no_unit_warning_on_a_right_log_that_accelerates(scenario):
    """A figure-8 turns the accelerometer's direction by its own acceleration, not a rotation:
    the gyroscope's scale check must not call right units wrong (it did, for figure8 seed 3)."""
    from imuscope.core.logs.checks import check_block
    from imuscope.core.simulator import simulate

    for seed in (1, 3, 5):
        assert check_block(simulate(scenario, duration_s=20.0, seed=seed)) == [], (scenario, seed)
