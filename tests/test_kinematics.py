"""Kinematics against independent oracles: the manual, finite differences, SVD."""

from dataclasses import replace

import numpy as np
import pytest

from servonet.errors import JointLimitError, KinematicsError, UnreachableError
from servonet.kinematics import (
    MECA500,
    MECA500_FLANGE,
    condition_number,
    damped_least_squares,
    damped_least_squares_solve,
    euler_xyz_to_matrix,
    forward_kinematics,
    geometric_jacobian,
    inverse_kinematics,
    manipulability,
    matrix_to_euler_xyz,
    matrix_to_pose,
    plain_inverse_solve,
    pose_to_matrix,
    tcp_velocity,
    unit_consistent_jacobian,
    within_joint_limits,
)

RNG = np.random.default_rng(1234)


def _random_q(n: int) -> np.ndarray:
    lo, hi = MECA500.joint_limits_deg[:5, 0], MECA500.joint_limits_deg[:5, 1]
    q = RNG.uniform(lo * 0.9, hi * 0.9, size=(n, 5))
    return np.hstack([q, RNG.uniform(-400, 400, size=(n, 1))])


def test_zero_pose_matches_the_meca500_manual():
    np.testing.assert_allclose(
        matrix_to_pose(forward_kinematics(np.zeros(6), MECA500_FLANGE)),
        [190, 0, 308, 0, 90, 0],
        atol=1e-9,
    )
    np.testing.assert_allclose(matrix_to_pose(forward_kinematics(np.zeros(6))), [245, 0, 253, 0, 90, 0], atol=1e-9)


def test_camera_axis_points_down_at_working_orientation():
    rot = euler_xyz_to_matrix([0, 90, 0])
    np.testing.assert_allclose(rot[:, 0], [0, 0, -1], atol=1e-12)


@pytest.mark.parametrize("q", list(_random_q(8)))
def test_jacobian_equals_finite_differences(q):
    jac = geometric_jacobian(q)
    h_rad = 1e-6
    numeric = np.empty((6, 6))
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = np.rad2deg(h_rad)
        t_plus, t_minus = forward_kinematics(q + dq), forward_kinematics(q - dq)
        numeric[:3, i] = (t_plus[:3, 3] - t_minus[:3, 3]) / (2 * h_rad)
        # Angular velocity from dR/dq R^T (skew-symmetric).
        d_rot = (t_plus[:3, :3] - t_minus[:3, :3]) / (2 * h_rad)
        omega = d_rot @ forward_kinematics(q)[:3, :3].T
        numeric[3:, i] = [omega[2, 1], omega[0, 2], omega[1, 0]]
    np.testing.assert_allclose(jac, numeric, atol=1e-5)


def test_tcp_velocity_units_are_mm_s_and_deg_s():
    q = np.array([10.0, -5, 30, 5, -40, 3])
    qdot_deg_s = np.array([1.0, 2, -3, 4, 5, -6])
    dt = 1e-5
    p0 = forward_kinematics(q)[:3, 3]
    p1 = forward_kinematics(q + qdot_deg_s * dt)[:3, 3]
    v = tcp_velocity(q, qdot_deg_s)
    np.testing.assert_allclose(v[:3], (p1 - p0) / dt, rtol=1e-3, atol=1e-4)
    # Pure J6 rotation at 10 deg/s: |w| = 10 deg/s about the flange axis.
    w = tcp_velocity(q, np.array([0, 0, 0, 0, 0, 10.0]))[3:]
    assert np.linalg.norm(w) == pytest.approx(10.0)


def test_dls_equals_the_formula_and_its_svd_form():
    jac = RNG.normal(size=(6, 6))
    lam = 0.03
    expected = jac.T @ np.linalg.inv(jac @ jac.T + lam**2 * np.eye(6))
    np.testing.assert_allclose(damped_least_squares(jac, lam), expected, atol=1e-10)
    u, s, vt = np.linalg.svd(jac)
    svd_form = vt.T @ np.diag(s / (s**2 + lam**2)) @ u.T
    np.testing.assert_allclose(damped_least_squares(jac, lam), svd_form, atol=1e-10)
    v = RNG.normal(size=6)
    np.testing.assert_allclose(damped_least_squares_solve(jac, v, lam), expected @ v, atol=1e-10)
    # lambda -> 0 recovers the plain inverse on a well-conditioned matrix.
    np.testing.assert_allclose(damped_least_squares_solve(jac, v, 1e-9), plain_inverse_solve(jac, v), atol=1e-6)


def test_dls_stays_bounded_at_the_wrist_singularity_where_the_inverse_blows_up():
    q_base = inverse_kinematics(np.array([255.0, 0, 250, 0, 90, 0]), np.zeros(6))
    # 10 mm/s down plus a little angular noise, as a CNN's output carries.
    twist = np.array([0, 0, -10.0, 0.01, 0.01, 0.01])
    rates = []
    for q5 in (5.0, 0.5, 0.05, 0.005):
        q = q_base.copy()
        q[4] = q5
        jac = unit_consistent_jacobian(geometric_jacobian(q), 100.0)
        v = twist.copy()
        v[:3] /= 100.0
        rates.append(
            (
                np.abs(damped_least_squares_solve(jac, v, 0.03)).max(),
                np.abs(plain_inverse_solve(jac, v)).max(),
            )
        )
    dls, plain = np.array(rates).T
    assert dls.max() < 1.0  # rad/s, bounded
    assert plain[-1] > 100 * plain[0]  # the plain inverse grows as q5 -> 0
    assert condition_number(unit_consistent_jacobian(geometric_jacobian(np.zeros(6)), 100)) > 1e12


def test_manipulability_and_condition_number_on_a_known_matrix():
    jac = np.diag([3.0, 2, 1, 1, 1, 0.5])
    assert manipulability(jac) == pytest.approx(3.0)
    assert condition_number(jac) == pytest.approx(6.0)
    scaled = unit_consistent_jacobian(np.eye(6) * 100, 100.0)
    np.testing.assert_allclose(np.diag(scaled), [1, 1, 1, 100, 100, 100])


@pytest.mark.parametrize("euler", [[10, 20, 30], [-170, 45, 100], [0, 90, 0], [30, -90, 10], [5, 89.9, -7]])
def test_euler_round_trip(euler):
    rot = euler_xyz_to_matrix(euler)
    np.testing.assert_allclose(euler_xyz_to_matrix(matrix_to_euler_xyz(rot)), rot, atol=1e-9)
    np.testing.assert_allclose(rot, _rx(euler[0]) @ _ry(euler[1]) @ _rz(euler[2]), atol=1e-12)


def _rx(a):
    c, s = np.cos(np.deg2rad(a)), np.sin(np.deg2rad(a))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(np.deg2rad(a)), np.sin(np.deg2rad(a))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(np.deg2rad(a)), np.sin(np.deg2rad(a))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# The working region (README, Working region): die x in [235, 275], y in [-65, 65] at z_a = 17 up to the
# base pose's z = 190, and the singularity scenario's start.
WORKSPACE = [[x, y, z, 0, 90, 0] for x in (235, 255, 275) for y in (-65, -30, 0, 30, 65) for z in (17, 40, 190)] + [
    [255, 0, 300, 0, 90, 0]
]


@pytest.mark.parametrize("pose", WORKSPACE)
def test_ik_round_trips_over_the_working_region_from_home(pose):
    q = inverse_kinematics(np.array(pose, float), np.zeros(6))
    assert within_joint_limits(q)
    np.testing.assert_allclose(forward_kinematics(q), pose_to_matrix(pose), atol=1e-7)


def test_j5_is_the_real_arms_range():
    np.testing.assert_array_equal(MECA500.joint_limits_deg[4], [-115.0, 115.0])
    np.testing.assert_array_equal(MECA500.joint_limits_deg[5], [-36000.0, 36000.0])


@pytest.mark.parametrize("pose", [[210, 0, 17, 0, 90, 0], [225, 0, 17, 0, 90, 0], [228, 0, 17, 0, 90, 0]])
def test_the_thesis_region_arrival_needs_j5_past_its_range(pose):
    # The TCP at [210, 0, 17] needs q5 = -124.8 deg; every x < ~229 mm on y = 0 needs |q5| > 115 deg.
    wide = replace(
        MECA500, joint_limits_deg=MECA500.joint_limits_deg * np.array([[1.0, 1.0]] * 4 + [[2.0, 2.0]] + [[1.0, 1.0]])
    )
    q_wide = inverse_kinematics(np.array(pose, float), np.zeros(6), wide)
    assert abs(q_wide[4]) > 115.0
    with pytest.raises(JointLimitError, match="joint ranges"):
        inverse_kinematics(np.array(pose, float), np.zeros(6))


def test_ik_returns_the_solution_nearest_the_seed():
    for q_true in _random_q(20):
        pose = matrix_to_pose(forward_kinematics(q_true))
        q = inverse_kinematics(pose, q_true + RNG.normal(scale=2.0, size=6))
        np.testing.assert_allclose(q, q_true, atol=1e-6)


def test_ik_keeps_j6_multi_turn_near_the_seed():
    seed = np.array([0, -7.9, 36.4, 0, -28.4, 720.0])
    q = inverse_kinematics(np.array([255.0, 0, 190, 0, 90, 0]), seed)
    assert q[5] == pytest.approx(720.0, abs=1e-6)


def test_ik_errors_are_clear():
    with pytest.raises(UnreachableError, match="out of reach"):
        inverse_kinematics(np.array([600.0, 0, 100, 0, 90, 0]), np.zeros(6))
    with pytest.raises(JointLimitError, match="joint ranges"):
        # Reached by q = [178, 0, 30, 0, -30, 0]: J1 beyond +-175 deg.
        pose = matrix_to_pose(forward_kinematics(np.array([178.0, 0, 30, 0, -30, 0])))
        inverse_kinematics(pose, np.zeros(6))
    with pytest.raises(KinematicsError, match="pose"):
        inverse_kinematics(np.array([np.nan, 0, 0, 0, 0, 0]), np.zeros(6))
    with pytest.raises(KinematicsError, match="shape"):
        forward_kinematics(np.zeros(5))
