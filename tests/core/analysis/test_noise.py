"""Sensor noise from a still log (imuscope.core.analysis.allan, ``imuscope noise``): the simulator's own noise model
is what the Allan deviation must recover."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("allantools")

from imuscope.core.analysis.allan import (
    BIAS_INSTABILITY_FACTOR,  # noqa: E402
    allan_deviation,  # noqa: E402
    allan_report,  # noqa: E402
    cluster_taus,  # noqa: E402
)
from imuscope.core.simulator import simulate  # noqa: E402
from imuscope.core.simulator.errors import ErrorModel  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
DT = 0.004
# white noise per sample and the converters' quantisation step (4369 counts/g, 49.65 counts/(°/s))
GYRO_WHITE_DPS = float(np.hypot(ErrorModel.gyro_noise_dps, (1 / 49.65) / np.sqrt(12)))
ACC_WHITE_G = float(np.hypot(ErrorModel.accel_noise_g, (1 / 4369) / np.sqrt(12)))


@pytest.fixture(scope="module")
def ten_minutes_still():
    return simulate("rest", duration_s=600.0, seed=11)


def test_white_noise_follows_the_minus_half_slope():
    values = np.random.default_rng(3).normal(size=(60000, 3)) * 0.1
    curve = allan_deviation(values, DT, "°/s")
    expected = 0.1 * np.sqrt(DT / curve.tau_s)
    clusters = len(values) * DT / curve.tau_s
    # within three standard errors of an Allan deviation from that many clusters, ~1/√(2·clusters)
    assert np.all(np.abs(curve.adev / expected[:, None] - 1) < 3 / np.sqrt(2 * clusters)[:, None])
    assert curve.tau_s[0] == pytest.approx(DT) and curve.tau_s[-1] <= len(values) * DT / 9


def test_the_cluster_times_are_whole_samples_log_spaced_up_to_a_ninth_of_the_log():
    taus = cluster_taus(9000, DT)
    m = taus / DT
    np.testing.assert_allclose(m, np.round(m))
    assert m[0] == 1 and m[-1] == 1000 and np.all(np.diff(m) > 0)
    assert 30 <= len(taus) <= 40  # ~12 a decade over three decades


def test_the_simulated_units_random_walks_are_recovered(ten_minutes_still):
    report = allan_report(ten_minutes_still)
    gyro, acc = report["figures"]["gyro"], report["figures"]["acc"]
    for axis in "xyz":
        assert gyro.axes[axis].white == pytest.approx(GYRO_WHITE_DPS * np.sqrt(DT), rel=0.05)
        assert acc.axes[axis].white == pytest.approx(ACC_WHITE_G * np.sqrt(DT), rel=0.05)
    quoted = gyro.quoted()["x"]
    assert quoted["arw_deg_per_sqrt_h"] == pytest.approx(
        GYRO_WHITE_DPS * np.sqrt(DT) * 60, rel=0.05
    )  # 0.36 °/√h
    assert acc.quoted()["y"]["vrw_mps_per_sqrt_h"] == pytest.approx(
        ACC_WHITE_G * np.sqrt(DT) * 9.80665 * 60, rel=0.05
    )
    # the bias instability is the curve's floor over 0.664
    curve = report["curves"]["gyro"]
    assert gyro.axes["z"].bias_instability == pytest.approx(
        curve.adev[:, 2].min() / BIAS_INSTABILITY_FACTOR
    )


def test_a_drifting_bias_shows_as_rate_random_walk():
    walk = 2e-3  # °/s per √s: the curve turns up after ~5 s
    block = simulate(
        "rest", duration_s=600.0, seed=12, errors=ErrorModel(gyro_bias_walk_dps_per_sqrt_s=walk)
    )
    gyro = allan_report(block)["figures"]["gyro"]
    for axis in "xyz":
        noise = gyro.axes[axis]
        assert noise.floor_reached and 1.0 < noise.bias_instability_tau_s < 30.0
        assert noise.rate_random_walk == pytest.approx(walk, rel=0.35)


def test_gaps_and_too_few_samples_are_refused_plainly():
    with pytest.raises(ValueError, match="at least"):
        allan_deviation(np.zeros((10, 3)), DT, "g")
    values = np.zeros((1000, 3))
    values[5, 1] = np.nan
    with pytest.raises(ValueError, match="gaps"):
        allan_deviation(values, DT, "g")


def test_a_still_stretch_with_a_silence_is_refused_with_where_it_is(ten_minutes_still):
    from imuscope.core.analysis.allan import still_allan_report

    whole = ten_minutes_still.take(slice(0, 15000))  # 60 s
    assert still_allan_report(whole)["reason"] is None
    paused = whole.take(
        np.flatnonzero((whole.time_s < 30.0) | (whole.time_s > 30.5))
    )  # the device paused
    assert still_allan_report(paused)["reason"].startswith("a silence of 0.508 s after 29.996 s")


# --- the command -------------------------------------------------------------------------------
def _noise(*args):
    return subprocess.run(
        [sys.executable, "-m", "app", "noise", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_noise_on_a_still_recording_prints_the_data_sheet_figures(tmp_path, write_sim_log):
    log = write_sim_log(tmp_path / "still.csv", "rest", 60.0, seed=13)
    result = _noise(log)
    assert result.returncode == 0, result.stderr
    assert "ACCEPTED" in result.stdout and "angle random walk 0.3" in result.stdout
    assert (
        "velocity random walk 0.01" in result.stdout and "≤" in result.stdout
    )  # 60 s: no floor yet
    out = json.loads(_noise(log, "--json").stdout)
    assert out["accepted"] is True and out["still_fraction"] == 1.0
    assert out["figures"]["gyro"]["quoted"]["z"]["arw_deg_per_sqrt_h"] == pytest.approx(
        0.361, rel=0.1
    )
    assert len(out["curves"]["acc"]["tau_s"]) == len(out["curves"]["acc"]["adev"])


def test_noise_refuses_a_moving_board_and_a_short_log_and_names_a_bad_file(
    tmp_path, sim_log, write_sim_log
):
    moving = _noise(sim_log)
    assert moving.returncode == 3 and "the board moves" in moving.stdout
    result = _noise(write_sim_log(tmp_path / "short.csv", "rest", 5.0, seed=1))
    assert result.returncode == 3 and "too short" in result.stdout
    broken = tmp_path / "broken.csv"
    broken.write_text("# imuscope log v1\ntime_s,acc_x_g\n0.0,zero\n")
    result = _noise(broken)
    assert (
        result.returncode == 2
        and "broken.csv" in result.stderr
        and "Traceback" not in result.stderr
    )


# --- in the window -----------------------------------------------------------------------------
@pytest.mark.gui
def test_the_noise_of_a_selected_still_range_is_shown_with_its_curves(
    replay, write_sim_log, qtbot, tmp_path, sim_log
):
    pytest.importorskip("pyqtgraph.opengl")
    window = replay(write_sim_log(tmp_path / "still.csv", "rest", 60.0, seed=14))
    window.range.select_range(window.clock.start_s + 5.0, window.clock.start_s + 55.0)
    with qtbot.waitSignal(window.range.noise_shown, timeout=60000) as shown:
        window.range.range_panel.noise_button.click()
    dialog = shown.args[0]
    assert dialog.isVisible() and dialog.report["reason"] is None
    assert dialog.report["samples"] == pytest.approx(50 / DT, abs=2)
    text = dialog.figures.text()
    assert "angle random walk 0.3" in text and "velocity random walk 0.01" in text
    for plot in dialog.plots.values():
        curves = plot.getPlotItem().listDataItems()
        assert len(curves) == 3 and len(curves[0].xData) > 20
    picture = tmp_path / "allan.png"
    assert dialog.save_png(str(picture))
    from pyqtgraph.Qt import QtGui

    image = QtGui.QImage(str(picture))
    assert image.width() == dialog.width() and image.height() == dialog.height()
    dialog.close()

    # a moving stretch: no figures, and the dialog says why
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    window.range.select_range(window.clock.start_s, window.clock.stop_s)
    with qtbot.waitSignal(window.range.noise_shown, timeout=60000) as shown:
        window.range.range_panel.noise_button.click()
    assert "Not noise figures: the board moves" in shown.args[0].figures.text()
    shown.args[0].close()


def test_one_real_imu_gives_the_same_noise_figures_in_two_recordings():
    """BROAD trials 14 and 21 start with ~35 s of rest, recorded with the same IMU: white noise is
    a property of the sensor, so both must read the same figures (and as still)."""
    broad = ROOT.parent / "shared" / "data" / "broad"
    paths = [
        broad / "14_undisturbed_slow_translation_with_breaks_B.mat",
        broad / "21_undisturbed_fast_combined.mat",
    ]
    if not all(p.exists() for p in paths):
        pytest.skip(f"the shared BROAD recordings are not at {broad}")
    from imuscope.core.analysis.allan import still_allan_report
    from imuscope.core.logs import open_log

    reports = [still_allan_report(open_log(p).read_all().slice_time(1.0, 30.0)) for p in paths]
    assert all(r["reason"] is None and r["still_fraction"] > 0.99 for r in reports)
    for sensor, key in (("gyro", "arw_deg_per_sqrt_h"), ("acc", "vrw_mps_per_sqrt_h")):
        first, second = (r["figures"][sensor].quoted() for r in reports)
        for axis in "xyz":
            assert first[axis][key] == pytest.approx(second[axis][key], rel=0.15), (sensor, axis)
