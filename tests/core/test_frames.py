"""Quaternion and frame maths against scipy's rotations (an independent oracle)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imuscope.core import frames
from imuscope.core.fusion.quat_scan import ROTATE_CHUNK, rotate4

rng = np.random.default_rng(7)
Q = frames.quat_normalize(rng.standard_normal((2000, 4)))
V = rng.standard_normal((2000, 3))


def scipy_rotation(q):
    return Rotation.from_quat(frames.quat_scipy_xyzw(q))


def test_rotate_matches_scipy():
    np.testing.assert_allclose(frames.quat_rotate(Q, V), scipy_rotation(Q).apply(V), atol=1e-12)
    np.testing.assert_allclose(
        frames.quat_rotate_inverse(Q, V), scipy_rotation(Q).inv().apply(V), atol=1e-12
    )


@pytest.mark.parametrize("n", [1, ROTATE_CHUNK, 2 * ROTATE_CHUNK + 37])
def test_the_blocked_rotation_kernel_matches_scipy_across_its_chunks(n):
    """rotate4 works through cache-sized chunks on strided views of (n, 4) and (n, 3) arrays; every
    chunk, the short last one included, must rotate exactly like scipy."""
    q = frames.quat_normalize(rng.standard_normal((n, 4)))
    v = rng.standard_normal((n, 3))
    world = rotate4(q.T, v.T)  # views with a 32- and 24-byte stride, as the pipeline passes them
    np.testing.assert_allclose(world.T, scipy_rotation(q).apply(v), atol=1e-12)


def test_multiply_composes_like_scipy():
    P = frames.quat_normalize(rng.standard_normal((2000, 4)))
    expected = (scipy_rotation(P) * scipy_rotation(Q)).as_matrix()
    np.testing.assert_allclose(
        frames.quat_to_matrix(frames.quat_multiply(P, Q)), expected, atol=1e-12
    )


def test_matrix_round_trip_and_scipy():
    matrices = frames.quat_to_matrix(Q)
    np.testing.assert_allclose(matrices, scipy_rotation(Q).as_matrix(), atol=1e-12)
    back = frames.quat_from_matrix(matrices)
    assert np.all(frames.quat_angle_deg(back, Q) < 1e-6)


def test_rotvec_matches_scipy_including_zero():
    rotvec = rng.standard_normal((500, 3))
    rotvec[0] = 0.0
    rotvec[1] = 1e-10
    q = frames.quat_from_rotvec(rotvec)
    np.testing.assert_allclose(
        frames.quat_to_matrix(q), Rotation.from_rotvec(rotvec).as_matrix(), atol=1e-12
    )
    np.testing.assert_allclose(
        frames.quat_to_rotvec(frames.quat_from_rotvec(rotvec[2:] * 0.5)),
        rotvec[2:] * 0.5,
        atol=1e-9,
    )


def test_euler_is_zyx_like_scipy():
    euler = frames.quat_to_euler_deg(Q)
    expected = scipy_rotation(Q).as_euler("ZYX", degrees=True)[
        :, ::-1
    ]  # scipy gives yaw, pitch, roll
    np.testing.assert_allclose(euler, expected, atol=1e-7)
    assert np.all(frames.quat_angle_deg(frames.quat_from_euler_deg(euler), Q) < 1e-6)


def test_enu_to_gl_is_the_interfaces_mapping():
    # world (E, N, U) is drawn at GL (E, U, −N): north goes into the screen (−z), up is +y
    np.testing.assert_array_equal(frames.enu_to_gl([1.0, 2.0, 3.0]), [1.0, 3.0, -2.0])
    np.testing.assert_allclose(frames.gl_to_enu(frames.enu_to_gl(V)), V)
    assert np.linalg.det(frames.ENU_TO_GL) == pytest.approx(1.0)  # a rotation: handedness kept


def test_slerp_endpoints_and_midpoint():
    p, q = Q[:100], Q[100:200]
    np.testing.assert_allclose(frames.quat_angle_deg(frames.quat_slerp(p, q, 0.0), p), 0, atol=1e-5)
    np.testing.assert_allclose(frames.quat_angle_deg(frames.quat_slerp(p, q, 1.0), q), 0, atol=1e-5)
    mid = frames.quat_slerp(p, q, 0.5)
    np.testing.assert_allclose(
        frames.quat_angle_deg(mid, p), frames.quat_angle_deg(mid, q), atol=1e-6
    )


def test_the_compass_yaw_is_the_true_yaw_whatever_the_estimates_heading_error():
    from imuscope.core.frames import (
        compass_yaw_deg,
        quat_from_axis_angle,
        quat_from_euler_deg,
        quat_multiply,
        quat_rotate_inverse,
        quat_to_euler_deg,
    )

    rng = np.random.default_rng(5)
    truth = quat_from_euler_deg(
        np.column_stack(
            [rng.uniform(-40, 40, 50), rng.uniform(-40, 40, 50), rng.uniform(-180, 180, 50)]
        )
    )
    field_enu = np.array([0.0, 0.2, -0.45])  # north and down, gauss
    measured = quat_rotate_inverse(truth, np.tile(field_enu, (50, 1)))
    true_yaw = quat_to_euler_deg(truth)[:, 2]
    np.testing.assert_allclose(compass_yaw_deg(truth, measured), true_yaw, atol=1e-9)
    heading_error = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.deg2rad(25.0))
    estimate = quat_multiply(
        np.tile(heading_error, (50, 1)), truth
    )  # 25° too far counter-clockwise
    off = (quat_to_euler_deg(estimate)[:, 2] - true_yaw + 180) % 360 - 180
    np.testing.assert_allclose(off, 25.0, atol=1e-9)
    np.testing.assert_allclose(
        compass_yaw_deg(estimate, measured), true_yaw, atol=1e-9
    )  # the compass says where it is
    assert np.isnan(compass_yaw_deg(truth[:1], np.full((1, 3), np.nan))).all()
