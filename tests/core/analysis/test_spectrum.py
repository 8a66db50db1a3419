"""The sensors' amplitude spectra (imuscope.core.analysis.spectrum, ``imuscope spectrum``, Spectrum… in the range
panel): the simulator's noise model sets the floor, injected vibrations are found where they
are, and a real walk's cadence matches the strides the stationary detector counts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.logs import open_log
from imuscope.core.simulator import simulate
from imuscope.core.simulator.errors import ErrorModel
from imuscope.core.analysis.spectrum import MAX_BRIDGED_FRACTION, report_lines, spectrum_report

ROOT = Path(__file__).resolve().parents[3]
FS_HZ = 250.0
# white noise per sample and the converters' quantisation step (4369 counts/g, 49.65 counts/(°/s))
GYRO_WHITE_DPS = float(np.hypot(ErrorModel.gyro_noise_dps, (1 / 49.65) / np.sqrt(12)))
ACC_WHITE_G = float(np.hypot(ErrorModel.accel_noise_g, (1 / 4369) / np.sqrt(12)))
GAIT = ROOT.parent / "shared" / "data" / "xio-gait" / "short_walk.csv"


@pytest.fixture(scope="module")
def two_minutes_still():
    return simulate("rest", duration_s=120.0, seed=2)


def test_the_noise_floor_is_the_simulated_white_noise(two_minutes_still):
    report = spectrum_report(two_minutes_still)
    assert set(report.sensors) == {"acc", "gyro", "mag"} and not report.left_out
    # white noise of σ per sample: a one-sided density of σ·√(2/fs) at every frequency
    np.testing.assert_allclose(
        report.sensors["gyro"].floor, GYRO_WHITE_DPS * np.sqrt(2 / FS_HZ), rtol=0.05
    )
    np.testing.assert_allclose(
        report.sensors["acc"].floor, ACC_WHITE_G * np.sqrt(2 / FS_HZ), rtol=0.05
    )
    for spectrum in report.sensors.values():
        assert all(not lines for lines in spectrum.lines.values()), "white noise has no lines"
    assert report.still_fraction == 1.0 and "include motion" not in "\n".join(report_lines(report))
    walking = spectrum_report(simulate("walk", duration_s=20.0, seed=2))
    assert walking.still_fraction < 0.8 and "floors include motion" in "\n".join(
        report_lines(walking)
    )


def test_the_floor_agrees_with_the_allan_white_noise_of_the_same_samples(two_minutes_still):
    pytest.importorskip("allantools")
    from imuscope.core.analysis.allan import allan_report

    allan = allan_report(two_minutes_still)
    report = spectrum_report(two_minutes_still)
    for sensor in ("gyro", "acc"):
        white = np.array([allan["figures"][sensor].axes[axis].white for axis in "xyz"])
        # one-sided density against the Allan coefficient (two-sided): a factor √2
        np.testing.assert_allclose(report.sensors[sensor].floor, np.sqrt(2) * white, rtol=0.1)


def test_injected_vibrations_are_found_at_their_frequency_and_amplitude(two_minutes_still):
    block = two_minutes_still.take(slice(None))
    block.acc_g = block.acc_g.copy()
    block.gyro_dps = block.gyro_dps.copy()
    block.acc_g[:, 0] += 0.05 * np.sin(2 * np.pi * 7.3 * block.time_s)
    block.gyro_dps[:, 2] += 0.5 * np.sin(2 * np.pi * 31.17 * block.time_s + 1.0)
    report = spectrum_report(block)
    for sensor, axis, freq_hz, amplitude in (("acc", "x", 7.3, 0.05), ("gyro", "z", 31.17, 0.5)):
        lines = report.sensors[sensor].lines
        [line] = lines[axis]
        assert line.freq_hz == pytest.approx(freq_hz, abs=report.resolution_hz / 4)  # between bins
        assert line.rms == pytest.approx(amplitude / np.sqrt(2), rel=0.1)
        assert not any(lines[other] for other in "xyz" if other != axis)


def test_the_spectrogram_follows_a_rising_vibration(two_minutes_still):
    from imuscope.core.analysis.spectrum import spectrogram

    block = two_minutes_still.take(slice(0, 15000))  # 60 s
    block.acc_g = block.acc_g.copy()
    t = block.time_s - block.time_s[0]
    block.acc_g[:, 1] += 0.05 * np.sin(
        2 * np.pi * (5.0 * t + 0.5 * (35.0 / 60.0) * t**2)
    )  # 5 → 40 Hz
    result = spectrogram(block, "acc")
    assert result.unit == "g" and result.asd.shape == (len(result.time_s), len(result.freq_hz))
    assert len(result.time_s) >= 128
    bin_hz = result.freq_hz[1] - result.freq_hz[0]
    expected_hz = 5.0 + 35.0 * (result.time_s - block.time_s[0]) / 60.0
    brightest_hz = result.freq_hz[np.argmax(result.asd, axis=1)]
    assert np.max(np.abs(brightest_hz - expected_hz)) <= bin_hz  # within a bin, all along
    with pytest.raises(ValueError, match="too short"):
        spectrogram(block.take(slice(0, 100)), "acc")


def test_short_gaps_are_bridged_and_said_a_silence_or_a_short_stretch_refused(two_minutes_still):
    block = two_minutes_still.take(slice(0, 20000))
    gappy = block.take(np.flatnonzero(np.arange(len(block)) % 100 != 50))  # one sample in 100 lost
    report = spectrum_report(gappy)
    assert report.samples == len(block)  # back on the 4 ms grid
    assert report.bridged["gyro"] == pytest.approx(0.01, abs=0.001)
    np.testing.assert_allclose(
        report.sensors["gyro"].floor, spectrum_report(block).sensors["gyro"].floor, rtol=0.05
    )
    repeated = block.take(
        np.sort(np.concatenate([np.arange(len(block)), np.arange(0, len(block), 7)]))
    )
    assert spectrum_report(repeated).samples == len(block)  # a repeated time stamp adds nothing
    silent = block.take(np.flatnonzero((block.time_s < 30.0) | (block.time_s > 31.0)))
    with pytest.raises(ValueError, match=r"a silence of 1\.008 s after 29\.996 s"):
        spectrum_report(silent)
    with pytest.raises(ValueError, match="too short: 100 samples"):
        spectrum_report(block.take(slice(0, 100)))


def test_a_constant_channel_has_no_lines():
    from imuscope.core.simulator.errors import ErrorModel

    ideal = spectrum_report(simulate("rest", duration_s=10.0, seed=1, errors=ErrorModel.ideal()))
    for (
        spectrum
    ) in ideal.sensors.values():  # only rounding noise, 1e-19 and below: nothing to report
        assert not any(spectrum.lines.values()) and np.all(spectrum.floor < 1e-12)


def test_a_compass_with_too_many_dropouts_is_left_out_with_the_reason(two_minutes_still):
    block = two_minutes_still.take(slice(0, 5000))
    block.mag_valid = np.random.default_rng(1).random(len(block)) > 2 * MAX_BRIDGED_FRACTION
    report = spectrum_report(block)
    assert set(report.sensors) == {"acc", "gyro"}
    assert "missing or invalid" in report.left_out["mag"]


def test_a_real_walks_cadence_is_the_stride_rate_the_stationary_detector_counts():
    if not GAIT.exists():
        pytest.skip(f"the shared x-io gait recording is not at {GAIT}")
    from imuscope.core.motion.zupt import ZUPT_PRESETS, StationaryDetector

    block = open_log(GAIT).read_all()
    still = StationaryDetector(ZUPT_PRESETS["foot"]).detect(
        block.acc_g, block.gyro_dps, float(np.median(np.diff(block.time_s)))
    )
    stance_starts = block.time_s[np.flatnonzero(np.diff(still.astype(int)) == 1) + 1]
    stride_hz = 1.0 / np.median(np.diff(stance_starts))  # ~0.86 Hz: one stance a stride
    report = spectrum_report(block)
    assert report.left_out == {"mag": "the log has no readings of it"}
    strongest = report.sensors["acc"].lines["x"][0]  # forward acceleration: once a stride
    assert strongest.freq_hz == pytest.approx(stride_hz, rel=0.05)
    # the gyro's pitch axis swings with the foot: its lines are the stride rate's harmonics
    for line in report.sensors["gyro"].lines["y"][:3]:
        harmonic = line.freq_hz / stride_hz
        assert abs(harmonic - round(harmonic)) < 0.1 and round(harmonic) >= 1


# --- the command -----------------------------------------------------------------------------
def _spectrum(*args):
    return subprocess.run(
        [sys.executable, "-m", "app", "spectrum", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_command_prints_floors_and_lines_and_writes_the_spectra(tmp_path, write_sim_log):
    log = write_sim_log(tmp_path / "still.csv", "rest", 30.0, seed=13)
    result = _spectrum(log, "--start-s", "2", "--csv", tmp_path / "out" / "spectra.csv")
    assert result.returncode == 0, result.stderr
    assert (
        "gyroscope:" in result.stdout
        and "noise floor 0.008" in result.stdout
        and "lines: none" in result.stdout
    )
    table = np.genfromtxt(tmp_path / "out" / "spectra.csv", delimiter=",", names=True)
    assert table.dtype.names[:2] == ("freq_hz", "acc_g_per_sqrt_hz_x")
    assert (
        "gyro_dps_per_sqrt_hz_z" in table.dtype.names
        and "mag_gauss_per_sqrt_hz_x" in table.dtype.names
    )
    assert table["freq_hz"][-1] == pytest.approx(FS_HZ / 2)
    upper = table["freq_hz"] > FS_HZ / 4
    assert np.median(table["gyro_dps_per_sqrt_hz_x"][upper]) == pytest.approx(
        GYRO_WHITE_DPS * np.sqrt(2 / FS_HZ), rel=0.1
    )

    result = _spectrum(log, "--json")
    out = json.loads(result.stdout)
    assert out["samples"] == 7500 and out["source_file"] == str(log)
    assert len(out["sensors"]["acc"]["freq_hz"]) == len(
        out["sensors"]["acc"]["asd_per_sqrt_hz"]["z"]
    )


def test_the_command_names_the_file_when_it_cannot(tmp_path, write_sim_log):
    log = write_sim_log(tmp_path / "short.csv", "rest", 0.5, seed=1)
    result = _spectrum(log)
    assert result.returncode == 2 and "short.csv" in result.stderr and "too short" in result.stderr
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = _spectrum(
        write_sim_log(tmp_path / "ok.csv", "rest", 5.0, seed=1), "--csv", blocker / "spectra.csv"
    )
    assert result.returncode == 2 and "spectra.csv: cannot write" in result.stderr
    assert "Traceback" not in result.stderr


# --- in the window ---------------------------------------------------------------------------
@pytest.mark.gui
def test_the_spectrum_of_a_selected_range_is_shown_with_its_lines(
    replay, write_sim_log, qtbot, tmp_path
):
    pytest.importorskip("pyqtgraph.opengl")
    window = replay(write_sim_log(tmp_path / "walk.csv", "walk", 40.0, seed=3))
    window.range.select_range(window.clock.start_s + 5.0, window.clock.start_s + 35.0)
    with qtbot.waitSignal(window.range.spectrum_shown, timeout=60000) as shown:
        window.range.range_panel.spectrum_button.click()
    dialog = shown.args[0]
    assert dialog.isVisible() and dialog.windowTitle() == "Spectrum — walk.csv, 5.0–35.0 s"
    assert dialog.report.samples == pytest.approx(30.0 * FS_HZ, abs=2)
    assert set(dialog.plots) == {"acc", "gyro", "mag"}
    gyro = dialog.report.sensors["gyro"]
    curves = dialog.plots["gyro"].getPlotItem().listDataItems()
    spectra = [c for c in curves if c.opts["symbol"] is None and len(c.xData) > 2]
    markers = [c for c in curves if c.opts["symbol"] == "t"]
    assert len(spectra) == 3 and np.all(spectra[0].xData > 0)  # log axis: no 0 Hz
    assert (
        sum(len(m.xData) for m in markers) == sum(len(lines) for lines in gyro.lines.values()) > 0
    )
    strongest = max(
        (line for lines in gyro.lines.values() for line in lines), key=lambda line: line.rms
    )
    assert f"{strongest.freq_hz:.3g} Hz" in dialog.figures.text()
    # the second page: one spectrogram a sensor, its cells spanning the range and the band
    assert [dialog.tabs.tabText(i) for i in range(dialog.tabs.count())] == [
        "Spectrum",
        "Spectrogram",
    ]
    assert set(dialog.spectrograms) == {"acc", "gyro", "mag"}
    result, image = dialog.spectrograms["gyro"]
    rect = image.mapRectToParent(image.boundingRect())
    assert rect.left() < window.clock.start_s + 5.5 and rect.right() > window.clock.start_s + 34.5
    assert rect.top() == pytest.approx(-0.5 * (result.freq_hz[1] - result.freq_hz[0]))
    assert rect.bottom() == pytest.approx(FS_HZ / 2 + 0.5 * (result.freq_hz[1] - result.freq_hz[0]))
    picture = tmp_path / "spectrum.png"
    assert dialog.save_png(str(picture))
    dialog.close()


def test_the_command_says_so_when_no_sensor_gives_a_spectrum(tmp_path):
    from imuscope.core.logs import write_log

    block = simulate("rest", duration_s=5.0, seed=1)
    for sensor, field in (("acc", "acc_g"), ("gyro", "gyro_dps"), ("mag", "mag_gauss")):
        values = getattr(block, field).copy()
        values[::2] = np.nan  # every other reading lost
        setattr(block, field, values)
        setattr(block, f"{sensor}_valid", np.isfinite(values).all(axis=1))
    path = tmp_path / "half.csv"
    write_log(path, block, {"device": "PhidgetSpatial 3/3/3 1056"})
    result = _spectrum(path, "--json", "--csv", tmp_path / "none.csv")
    assert result.returncode == 3, result.stderr
    out = json.loads(result.stdout)
    assert (
        out["accepted"] is False
        and "no sensor gave a spectrum" in out["reason"]
        and "50 %" in out["reason"]
    )
    assert not (tmp_path / "none.csv").exists()
