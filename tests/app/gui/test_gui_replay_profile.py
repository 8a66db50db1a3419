"""Replay applies the calibration recorded in the log header — and never applies one twice.

Runs the app's log-loading worker synchronously (``work()``), no display needed. Oracle: the same
samples with the offsets subtracted by hand, processed without any profile.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")

from imuscope.app.gui import backend  # noqa: E402
from imuscope.app.gui.workers import LoadLogJob  # noqa: E402

GYRO_OFFSETS_DPS = np.array([0.0, 0.0, 20.0])


@pytest.fixture(scope="module")
def rest_block():
    from imuscope.core.simulator import simulate

    return simulate("rest", duration_s=8.0, seed=1)


def _write(path, block, header):
    from imuscope.core.logs import CsvV1Writer

    writer = CsvV1Writer(
        path, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4, **header}
    )
    writer.write(block)
    writer.close()
    return path


def _heading_deg(quat) -> float:
    from scipy.spatial.transform import Rotation

    w, x, y, z = quat
    return float(Rotation.from_quat([x, y, z, w]).as_euler("ZYX", degrees=True)[0])


def test_the_profile_in_the_header_is_applied_to_the_replay(tmp_path, rest_block):
    log = _write(
        tmp_path / "with-profile.csv",
        rest_block,
        {"profile": {"gyro_offsets_dps": GYRO_OFFSETS_DPS.tolist()}},
    )
    loaded = LoadLogJob(log, "default", True).work()
    assert loaded.profile is not None and "gyro offsets" in backend.describe_profile(loaded.profile)

    from imuscope.core.logs import read_log

    by_hand = read_log(log)
    by_hand = replace(by_hand, gyro_dps=by_hand.gyro_dps - GYRO_OFFSETS_DPS)
    expected = backend.process_whole_block(by_hand, "default", True, None)
    np.testing.assert_allclose(loaded.results.quat, expected.quat, atol=1e-9)
    # and the correction matters: 20 °/s removed about z turns the heading by far more than noise
    plain = backend.process_whole_block(read_log(log), "default", True, None)
    turned = abs(
        (_heading_deg(loaded.results.quat[-1]) - _heading_deg(plain.quat[-1]) + 180) % 360 - 180
    )
    assert turned > 30.0


def test_the_drivers_record_of_corrections_already_applied_is_not_applied_again(
    tmp_path, rest_block
):
    # What the 1056 driver writes: the host-side and factory corrections it applied itself.
    header = {
        "calibration": {
            "host": {"gyro_offsets_dps": GYRO_OFFSETS_DPS.tolist()},
            "factory": {"gyro_gain": [1, 1, 1]},
        }
    }
    log = _write(tmp_path / "driver.csv", rest_block, header)
    loaded = LoadLogJob(log, "default", True).work()
    from imuscope.core.logs import read_log

    plain = backend.process_whole_block(read_log(log), "default", True, None)
    np.testing.assert_allclose(loaded.results.quat, plain.quat, atol=1e-12)
    assert backend.describe_profile(loaded.profile) == ""


def test_a_log_without_calibration_has_no_profile(tmp_path, rest_block):
    log = _write(tmp_path / "plain.csv", rest_block.take(slice(0, 500)), {})
    assert LoadLogJob(log, "default", True).work().profile is None


def test_the_status_names_zupt_tuning_only_when_the_thresholds_are_not_the_defaults():
    from imuscope.core.calibration.profiles import load_profile

    recorded = {"profile": load_profile("SIM-1056").as_header([])}  # spells out the hand thresholds
    assert "ZUPT" not in backend.describe_profile(recorded)
    assert backend.describe_profile({"zupt": {"gyro_threshold_dps": 20.0}}) == "ZUPT tuning"
    assert backend.describe_profile(backend.zupt_profile(recorded, "foot")) == "ZUPT tuning"


@pytest.mark.gui
def test_the_compare_choice_draws_its_attitude_dashed_in_the_attitude_plot(replay, sim_log, qtbot):
    """Another engine on the same samples, or the reference: its Euler angles beside the shown ones."""
    from pyqtgraph.Qt import QtCore

    from imuscope.core.frames import quat_to_euler_deg

    window = replay(sim_log)
    columns = window.session.replay_columns
    assert np.isnan(columns["cmp_yaw_deg"]).all()  # no compare choice: nothing dashed
    index = window.compare_choice.findData("seed")
    window.compare_choice.setCurrentIndex(index)
    window._on_compare_engine(index)
    qtbot.waitUntil(lambda: "seed" in window.loaded.compare_results, timeout=60000)
    qtbot.waitUntil(
        lambda: not np.isnan(window.session.replay_columns["cmp_yaw_deg"]).all(), timeout=5000
    )
    expected = quat_to_euler_deg(window.loaded.compare_results["seed"].quat)
    np.testing.assert_allclose(window.session.replay_columns["cmp_roll_deg"], expected[:, 0])
    curves = window.plots.items["euler"]  # the attitude plot's paths: three solid, three dashed
    dashed = [
        path
        for pen, path in zip(curves.pens, curves.paths)
        if pen.style() == QtCore.Qt.PenStyle.DashLine
    ]
    assert len(dashed) == 3 and all(path.elementCount() > 10 for path in dashed)  # drawn
    reference = window.compare_choice.findData("@reference")
    window.compare_choice.setCurrentIndex(reference)
    window._on_compare_engine(reference)
    np.testing.assert_allclose(
        window.session.replay_columns["cmp_yaw_deg"],
        quat_to_euler_deg(window.loaded.block.true_quat)[:, 2],
    )
    window.compare_choice.setCurrentIndex(0)
    window._on_compare_engine(0)
    assert np.isnan(window.session.replay_columns["cmp_pitch_deg"]).all()
