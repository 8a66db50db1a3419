"""Sensor noise from a still log (core.allan, ``imuscope noise``): the simulator's own noise model
is what the Allan deviation must recover."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("allantools")

from core.allan import BIAS_INSTABILITY_FACTOR, allan_deviation, allan_report, cluster_taus  # noqa: E402
from core.simulator import simulate  # noqa: E402
from core.simulator.errors import ErrorModel  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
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
    assert quoted["arw_deg_per_sqrt_h"] == pytest.approx(GYRO_WHITE_DPS * np.sqrt(DT) * 60, rel=0.05)  # 0.36 °/√h
    assert acc.quoted()["y"]["vrw_mps_per_sqrt_h"] == pytest.approx(ACC_WHITE_G * np.sqrt(DT) * 9.80665 * 60, rel=0.05)
    # the bias instability is the curve's floor over 0.664
    curve = report["curves"]["gyro"]
    assert gyro.axes["z"].bias_instability == pytest.approx(curve.adev[:, 2].min() / BIAS_INSTABILITY_FACTOR)


def test_a_drifting_bias_shows_as_rate_random_walk():
    walk = 2e-3  # °/s per √s: the curve turns up after ~5 s
    block = simulate("rest", duration_s=600.0, seed=12, errors=ErrorModel(gyro_bias_walk_dps_per_sqrt_s=walk))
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


# --- the command -------------------------------------------------------------------------------
def _noise(*args):
    return subprocess.run([sys.executable, "-m", "app", "noise", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_noise_on_a_still_recording_prints_the_data_sheet_figures(tmp_path):
    from core.logs import CsvV1Writer

    log = tmp_path / "still.csv"
    with CsvV1Writer(log, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}) as writer:
        writer.write(simulate("rest", duration_s=60.0, seed=13))
    result = _noise(log)
    assert result.returncode == 0, result.stderr
    assert "ACCEPTED" in result.stdout and "angle random walk 0.3" in result.stdout
    assert "velocity random walk 0.01" in result.stdout and "≤" in result.stdout  # 60 s: no floor yet
    out = json.loads(_noise(log, "--json").stdout)
    assert out["accepted"] is True and out["still_fraction"] == 1.0
    assert out["figures"]["gyro"]["quoted"]["z"]["arw_deg_per_sqrt_h"] == pytest.approx(0.361, rel=0.1)
    assert len(out["curves"]["acc"]["tau_s"]) == len(out["curves"]["acc"]["adev"])


def test_noise_refuses_a_moving_board_and_a_short_log_and_names_a_bad_file(tmp_path, sim_log):
    moving = _noise(sim_log)
    assert moving.returncode == 3 and "the board moves" in moving.stdout
    from core.logs import CsvV1Writer

    short = tmp_path / "short.csv"
    with CsvV1Writer(short, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}) as writer:
        writer.write(simulate("rest", duration_s=5.0, seed=1))
    result = _noise(short)
    assert result.returncode == 3 and "too short" in result.stdout
    broken = tmp_path / "broken.csv"
    broken.write_text("# imuscope log v1\ntime_s,acc_x_g\n0.0,zero\n")
    result = _noise(broken)
    assert result.returncode == 2 and "broken.csv" in result.stderr and "Traceback" not in result.stderr
