"""A motion-capture reference in its own frames is aligned before scoring (and not with --no-align)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from imuscope.core.analysis.alignment import align_attitude, align_position, fit_frames
from imuscope.core.frames import quat_from_scipy_xyzw
from tests.support.formats import Motion, repoimu_text

ROOT = Path(__file__).resolve().parents[3]
WORLD = Rotation.from_euler("zyx", [117.0, 8.0, -4.0], degrees=True)
BODY = Rotation.from_euler("xyz", [35.0, -20.0, 160.0], degrees=True)


def as_wxyz(rotation: Rotation) -> np.ndarray:
    return quat_from_scipy_xyzw(np.atleast_2d(rotation.as_quat()))


def test_fit_recovers_both_rotations_against_an_independent_oracle():
    rng = np.random.default_rng(5)
    truth = Rotation.random(4000, random_state=6)
    noisy = truth * Rotation.from_rotvec(rng.normal(0, 0.03, (4000, 3)))
    reference = WORLD.inv() * truth * BODY.inv()
    for conjugate in (False, True):
        q_ref = as_wxyz(reference.inv() if conjugate else reference)
        fitted = fit_frames(as_wxyz(noisy), q_ref)
        assert fitted.conjugated is conjugate
        world_error = (Rotation.from_quat(np.roll(fitted.world_quat, -1)) * WORLD.inv()).magnitude()
        body_error = (Rotation.from_quat(np.roll(fitted.body_quat, -1)) * BODY.inv()).magnitude()
        assert np.degrees(world_error) < 0.3 and np.degrees(body_error) < 0.3
        aligned = Rotation.from_quat(np.roll(align_attitude(q_ref, fitted), -1, axis=1))
        assert np.degrees(np.median((aligned * truth.inv()).magnitude())) < 0.5


def test_position_yaw_is_fitted():
    rng = np.random.default_rng(1)
    est = np.cumsum(rng.normal(0, 0.1, (500, 3)), axis=0)
    ref = Rotation.from_euler("z", -40, degrees=True).apply(est) + [3.0, -2.0, 1.0]
    turned, yaw = align_position(ref, est)
    assert abs(yaw - 40.0) < 1e-6
    np.testing.assert_allclose(turned - turned[0], est - est[0], atol=1e-9)


def _score(path, *extra):
    run = subprocess.run(
        [sys.executable, "-m", "app", "score", str(path), "--engines", "vqf", "--json", *extra],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)["logs"][0]["scores"][0]


def test_score_aligns_a_repoimu_reference_by_default(tmp_path):
    path = tmp_path / "TStick_Test03_Trial1.csv"
    path.write_text(repoimu_text(Motion(), world=WORLD, body=BODY))
    aligned, raw = _score(path), _score(path, "--no-align")
    assert raw["alignment"] is None and raw["total_rmse_deg"] > 45.0
    assert aligned["total_rmse_deg"] < 3.0
    assert abs(aligned["alignment"]["world_angle_deg"] - np.degrees(WORLD.magnitude())) < 3.0
    assert abs(aligned["alignment"]["body_angle_deg"] - np.degrees(BODY.magnitude())) < 3.0
