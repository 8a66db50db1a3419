"""Wrong data caught: rows holding only a time stamp change nothing, unit mistakes are named on
every read, and a trajectory the motion cannot have made carries a warning in process --json."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.logs import open_log, read_log, write_log
from imuscope.core.logs.checks import check_block, trajectory_warnings
from imuscope.core.motion.pipeline import process_block
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate
from imuscope.core.analysis.truth import attitude_errors_deg
from tests.support.data import shared_data

ROOT = Path(__file__).resolve().parents[3]
SHARED = shared_data()


def with_time_stamp_rows(block: SampleBlock, rate_hz: float) -> tuple[SampleBlock, np.ndarray]:
    """``block`` with rows holding only a time stamp at ``rate_hz`` merged in (what a merge of two
    sensors' rates leaves); and where the original rows went."""
    extra_t = np.arange(block.time_s[0] + 1e-4, block.time_s[-1], 1.0 / rate_hz)
    t = np.concatenate([block.time_s, extra_t])
    order = np.argsort(t, kind="stable")
    empty = np.full((len(extra_t), 3), np.nan)
    stacked = {
        name: np.concatenate([getattr(block, name), empty])[order]
        for name in ("acc_g", "gyro_dps", "mag_gauss")
    }
    merged = SampleBlock(t[order], **stacked)
    return merged, np.flatnonzero(order < len(block))


@pytest.mark.parametrize("offline", [False, True])
def test_rows_holding_only_a_time_stamp_change_neither_path_nor_attitude(offline):
    block = simulate("walk", duration_s=40.0, seed=3).take(slice(None))
    block = SampleBlock(block.time_s, block.acc_g, block.gyro_dps, block.mag_gauss)
    plain = process_block(block, offline=offline)
    merged, original = with_time_stamp_rows(block, 137.0)
    result = process_block(merged, offline=offline)
    assert len(result) == len(merged)  # one results row per input row still
    at_original = result.take(original)
    assert np.max(attitude_errors_deg(at_original.quat, plain.quat)["total"]) < 1e-4
    np.testing.assert_allclose(at_original.pos_m, plain.pos_m, atol=1e-9)
    # a left-out row repeats the row before it, at its own time
    gap_rows = np.setdiff1d(np.arange(len(merged)), original)
    previous = original[np.searchsorted(original, gap_rows) - 1]
    inside = gap_rows > original[0]
    np.testing.assert_array_equal(result.pos_m[gap_rows[inside]], result.pos_m[previous[inside]])
    np.testing.assert_array_equal(result.time_s, merged.time_s)


def test_process_command_streams_time_stamp_rows_the_same(tmp_path):
    block = simulate("walk", duration_s=30.0, seed=4)
    block = SampleBlock(block.time_s, block.acc_g, block.gyro_dps, block.mag_gauss)
    merged, original = with_time_stamp_rows(block, 333.0)
    paths = {}
    for name, data in (("plain", block), ("merged", merged)):
        write_log(tmp_path / f"{name}.csv", data, {"device": "test"})
        out = tmp_path / f"{name}-results.csv"
        run = subprocess.run(
            [
                sys.executable,
                "-m",
                "app",
                "process",
                str(tmp_path / f"{name}.csv"),
                "--out",
                str(out),
                "--json",
            ],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        assert run.returncode == 0, run.stderr
        paths[name] = json.loads(run.stdout.strip().splitlines()[-1])["trajectory"]["path_m"]
    assert paths["merged"] == pytest.approx(paths["plain"], rel=1e-9)


@pytest.fixture(scope="module")
def recordings():
    found = [
        SHARED / "xio-fusion" / "sensor_data.csv",
        SHARED / "vqf" / "imu_data.npz",
        *sorted((SHARED / "broad").glob("*.mat"))[:3],
    ]
    found = [p for p in found if p.exists()]
    if not found:
        pytest.skip("shared recordings not present")
    return {p.name: read_log(p) for p in found}


def test_right_recordings_raise_no_warning(recordings):
    for name, block in recordings.items():
        assert check_block(block) == [], name


@pytest.mark.parametrize(
    "mistake,expected",
    [
        ("acc_mps2_as_g", "m/s² read as g"),
        ("acc_g_as_mps2", "g read as m/s²"),
        ("gravity_removed", "gravity removed"),
        ("gyro_rad_as_deg", "rad/s read as deg/s"),
        ("gyro_deg_as_rad", "deg/s read as rad/s"),
        ("mag_ut_as_gauss", "µT read as gauss"),
        ("mag_gauss_as_ut", "gauss read as µT"),
        ("time_ms_as_s", "milliseconds"),
        ("time_us_as_s", "microseconds"),
    ],
)
def test_unit_mistakes_are_named_with_what_to_do(recordings, mistake, expected):
    for name, block in recordings.items():
        wrong = {
            "acc_mps2_as_g": lambda b: replace(b, acc_g=b.acc_g * 9.80665),
            "acc_g_as_mps2": lambda b: replace(b, acc_g=b.acc_g / 9.80665),
            "gravity_removed": lambda b: replace(
                b, acc_g=b.acc_g - np.median(b.acc_g[:200], axis=0)
            ),
            "gyro_rad_as_deg": lambda b: replace(b, gyro_dps=np.deg2rad(b.gyro_dps)),
            "gyro_deg_as_rad": lambda b: replace(b, gyro_dps=np.rad2deg(b.gyro_dps)),
            "mag_ut_as_gauss": lambda b: replace(b, mag_gauss=b.mag_gauss * 100),
            "mag_gauss_as_ut": lambda b: replace(b, mag_gauss=b.mag_gauss / 100),
            "time_ms_as_s": lambda b: replace(b, time_s=b.time_s * 1e3),
            "time_us_as_s": lambda b: replace(b, time_s=b.time_s * 1e6),
        }[mistake](block)
        if mistake == "gravity_removed" and np.linalg.norm(block.acc_g[:200].std(axis=0)) > 0.02:
            continue  # the log does not start at rest: no gravity to subtract this way
        if mistake.startswith("mag") and not block.has_sensor("mag"):
            continue
        found = check_block(wrong)
        assert any(expected in message for message in found), (name, found)


def test_every_read_carries_the_findings(tmp_path, recordings):
    block = next(iter(recordings.values()))
    path = tmp_path / "wrong.csv"
    write_log(
        path,
        replace(block, acc_g=block.acc_g * 9.80665, mag_gauss=block.mag_gauss * 100),
        {"device": "test"},
    )
    warnings = open_log(path).warnings
    assert any("m/s² read as g" in w and str(path) in w for w in warnings), warnings
    assert any("µT read as gauss" in w for w in warnings), warnings


def test_trajectory_beyond_the_motion_is_warned():
    assert trajectory_warnings({"duration_s": 180.0, "path_m": 4000.0, "top_speed_mps": 45.0})
    assert not trajectory_warnings({"duration_s": 180.0, "path_m": 250.0, "top_speed_mps": 2.5})
    assert (
        len(trajectory_warnings({"duration_s": 180.0, "path_m": 4000.0, "top_speed_mps": 45.0}))
        == 2
    )


def test_process_json_lists_the_warnings(tmp_path, recordings):
    block = recordings.get("sensor_data.csv") or next(iter(recordings.values()))
    path = tmp_path / "wrong_units.csv"
    write_log(
        path, replace(block, acc_g=block.acc_g * 1.3), {"device": "test"}
    )  # a scale error: kilometres
    out = tmp_path / "r.csv"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "process",
            str(path),
            "--out",
            str(out),
            "--json",
            "--no-zupt",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    assert any("expected 1 g" in w for w in summary["warnings"]), summary["warnings"]
    assert any("top speed" in w for w in summary["warnings"]), summary["trajectory"]
