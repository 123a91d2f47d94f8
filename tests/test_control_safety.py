"""Safety supervisor: every rule on its own, with numbers a wrong rule would miss."""

import numpy as np
import pytest

from servonet.control import (
    ControlConfig,
    SafetyConfig,
    SafetyStatus,
    SafetySupervisor,
    ServoController,
    effective_condition_number,
    joint_limit_violations,
    singularity_scale,
    twist_to_joint_rates,
    uniform_speed_scale,
)
from servonet.kinematics import MECA500, geometric_jacobian, inverse_kinematics, unit_consistent_jacobian
from servonet.workspace import TablePlaneConfig, WorkspaceConfig

BASE_POSE = np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0])
Q_BASE = inverse_kinematics(BASE_POSE, np.zeros(6))
LIMITS = MECA500.joint_speed_limits_deg_s


def supervisor(**overrides) -> SafetySupervisor:
    """The supervisor as the controller builds it (floor from z_a, its margin and the default table plane)."""
    cfg = ControlConfig(safety=SafetyConfig(**overrides))
    return ServoController({"coarse": None}, cfg).safety


def test_uniform_speed_scale_keeps_direction_and_hits_the_tightest_limit():
    qdot = np.array([300.0, 0.0, 90.0, 0.0, 0.0, -100.0])  # J1 at 2x its 150 deg/s limit
    scaled, factor = uniform_speed_scale(qdot, LIMITS)
    assert factor == pytest.approx(0.5)
    np.testing.assert_allclose(scaled, qdot * 0.5)
    assert np.max(np.abs(scaled) / LIMITS) == pytest.approx(1.0)
    # per-joint clipping would give [150, 0, 90, 0, 0, -100]: a different direction
    assert not np.allclose(
        scaled / np.linalg.norm(scaled), np.clip(qdot, -LIMITS, LIMITS) / np.linalg.norm(np.clip(qdot, -LIMITS, LIMITS))
    )
    same, one = uniform_speed_scale(qdot * 0.1, LIMITS)
    assert one == 1.0 and np.array_equal(same, qdot * 0.1)


def test_speed_rule_in_supervisor_sets_status():
    sv = supervisor()
    qdot = np.array([0.0, 0.0, 0.0, 600.0, 0.0, 0.0])  # J4 at 2x 300 deg/s
    v = sv.check(Q_BASE, qdot, 190.0, 0.0)
    assert v.status == SafetyStatus.SPEED_SCALED
    assert v.speed_scale == pytest.approx(0.5)
    assert v.qdot_deg_s[3] == pytest.approx(300.0)


def test_joint_limit_blocks_only_motion_toward_the_limit():
    lim = MECA500.joint_limits_deg
    q = np.zeros(6)
    q[4] = lim[4, 0] + 0.2  # q5 0.2 deg inside its lower end
    toward = np.array([0.0, 0.0, 0.0, 0.0, -1.0, 0.0])
    assert joint_limit_violations(q, toward, lim, 0.5).tolist() == [False] * 4 + [True, False]
    assert not joint_limit_violations(q, -toward, lim, 0.5).any()  # away from the limit is allowed
    assert not joint_limit_violations(q, toward, lim, 0.1).any()  # outside a smaller margin
    q_hi = np.zeros(6)
    q_hi[0] = lim[0, 1] - 0.1
    assert joint_limit_violations(q_hi, np.array([1.0, 0, 0, 0, 0, 0]), lim, 0.5)[0]


def test_joint_limit_rule_halts_all_or_zeroes_the_joint():
    q = Q_BASE.copy()
    q[4] = MECA500.joint_limits_deg[4, 0] + 0.1  # inside the default 0.25 deg margin
    qdot = np.array([0.0, 1.0, 1.0, 0.0, -2.0, 0.0])
    v = supervisor().check(q, qdot, 100.0, 0.0)
    assert v.status & SafetyStatus.JOINT_LIMIT and v.halted and not np.any(v.qdot_deg_s)
    v = supervisor(halt_all_on_joint_limit=False).check(q, qdot, 100.0, 0.0)
    assert v.status & SafetyStatus.JOINT_LIMIT and not v.halted
    np.testing.assert_allclose(v.qdot_deg_s[[1, 2, 4]], [1.0, 1.0, 0.0])


def test_singularity_scale_is_linear_between_thresholds_and_only_when_approaching():
    assert singularity_scale(50.0, True, 60.0, 200.0) == 1.0
    assert singularity_scale(130.0, True, 60.0, 200.0) == pytest.approx(0.5)
    assert singularity_scale(200.0, True, 60.0, 200.0) == 0.0
    assert singularity_scale(1e6, False, 60.0, 200.0) == 1.0  # moving away is free


def test_effective_condition_number_matches_singular_values():
    jac = np.diag([4.0, 3.0, 2.0, 1.0, 0.5, 1e-6])
    assert effective_condition_number(jac, 0.0) == pytest.approx(4.0 / 1e-6, rel=1e-6)
    lam = 0.03
    assert effective_condition_number(jac, lam) == pytest.approx(np.sqrt((16 + lam**2) / (1e-12 + lam**2)))
    # the damped value is bounded by ~ s_max / lambda
    assert effective_condition_number(jac, lam) < 4.0 / lam + 1


def test_singularity_rule_decelerates_and_stops_near_q5_zero():
    # z = 253.5 on the descent from the singularity scenario's start z = 300: q5 ~ +0.5 deg, half a tick
    # from q5 = 0 at 5 deg/s
    q = inverse_kinematics(
        np.array([255.0, 0.0, 253.5, 0.0, 90.0, 0.0]),
        inverse_kinematics(np.array([255.0, 0, 300, 0, 90, 0]), np.zeros(6)),
    )
    assert abs(q[4]) < 1.0
    toward = np.array([0.0, 0.0, 0.0, 0.0, -5.0, 0.0])  # drives q5 toward 0
    if q[4] < 0:
        toward = -toward
    sv = supervisor(kappa_decelerate=20.0, kappa_hard_stop=1e9)
    kappa = effective_condition_number(unit_consistent_jacobian(geometric_jacobian(q), 100.0), ControlConfig().damping)
    v = sv.check(q, toward, 253.5, 0.0)
    assert v.status & SafetyStatus.SINGULARITY_DECEL
    assert v.singularity_scale == pytest.approx(1.0 - (kappa - 20.0) / (1e9 - 20.0), rel=1e-9)
    v = supervisor(kappa_decelerate=5.0, kappa_hard_stop=10.0).check(q, toward, 253.5, 0.0)
    assert v.status & SafetyStatus.SINGULARITY_STOP and v.halted and not np.any(v.qdot_deg_s)
    v = supervisor(kappa_decelerate=5.0, kappa_hard_stop=10.0).check(q, -toward, 253.5, 0.0)
    assert not v.status & (SafetyStatus.SINGULARITY_STOP | SafetyStatus.SINGULARITY_DECEL)


@pytest.mark.parametrize(
    "field, value",
    [("q", np.nan), ("qdot", np.inf), ("z", np.nan), ("input", np.nan)],
)
def test_nonfinite_anywhere_stops_and_ends(field, value):
    q, qdot, z, inp = Q_BASE.copy(), np.ones(6), 190.0, np.zeros(6)
    if field == "q":
        q[2] = value
    elif field == "qdot":
        qdot[0] = value
    elif field == "z":
        z = value
    else:
        inp[5] = value
    v = supervisor().check(q, qdot, z, 0.0, inputs=(inp,))
    assert v.status == SafetyStatus.NONFINITE and v.halted and v.ends_run
    assert not np.any(v.qdot_deg_s)


def test_stale_frame_gives_zero_command_but_not_the_end():
    sv = supervisor()
    assert sv.check(Q_BASE, np.ones(6), 190.0, 0.199).status == SafetyStatus.OK  # < 4 dt
    v = sv.check(Q_BASE, np.ones(6), 190.0, 0.201)
    assert v.status == SafetyStatus.STALE_FRAME and v.halted and not v.ends_run
    assert not np.any(v.qdot_deg_s)
    assert sv.check(Q_BASE, np.ones(6), 190.0, None).status == SafetyStatus.OK  # no frame used


def test_z_floor_now_and_one_tick_ahead():
    sv = supervisor(z_floor_margin_mm=3.0)  # floor 14 mm
    v = sv.check(Q_BASE, np.zeros(6), 13.9, 0.0)
    assert v.status == SafetyStatus.Z_FLOOR and v.ends_run
    # a command that would cross the floor within one tick from z = 15 mm
    q = inverse_kinematics(np.array([250.0, 0.0, 15.0, 0.0, 90.0, 0.0]), Q_BASE)
    from servonet.control import twist_to_joint_rates

    down, _ = twist_to_joint_rates(q, np.array([0, 0, -40.0, 0, 0, 0]), ControlConfig())  # 2 mm per tick
    assert sv.check(q, down, 15.0, 0.0).status == SafetyStatus.Z_FLOOR
    up, _ = twist_to_joint_rates(q, np.array([0, 0, 40.0, 0, 0, 0]), ControlConfig())
    assert not sv.check(q, up, 15.0, 0.0).status & SafetyStatus.Z_FLOOR


def test_z_floor_never_below_the_table_plane_whatever_z_a_says():
    # control.arrival_z_mm=-50 used to put the floor at -53 mm: the TCP went to z = -42.5 with no event.
    # Now the floor is the higher of z_a - 3 and the table plane (0) + clearance (5).
    low = ServoController({"coarse": None}, ControlConfig(arrival_z_mm=-50.0)).safety
    assert low.z_floor_mm == pytest.approx(5.0)
    q = inverse_kinematics(np.array([255.0, 0.0, 6.0, 0.0, 90.0, 0.0]), Q_BASE)
    assert low.check(q, np.zeros(6), 4.9, 0.0).status == SafetyStatus.Z_FLOOR
    down, _ = twist_to_joint_rates(q, np.array([0, 0, -40.0, 0, 0, 0]), ControlConfig())  # 2 mm per tick
    assert low.check(q, down, 6.0, 0.0).status == SafetyStatus.Z_FLOOR
    # a table 20 mm up (workspace.table.z_mm) raises the floor above the default z_a - 3 = 14
    high_table = WorkspaceConfig(table=TablePlaneConfig(z_mm=20.0, clearance_mm=5.0))
    assert ServoController({"coarse": None}, ControlConfig(), workspace=high_table).safety.z_floor_mm == 25.0
    assert supervisor().z_floor_mm == pytest.approx(14.0)  # default: z_a 17 - 3 is above the table floor 5


def test_status_names():
    s = SafetyStatus.SPEED_SCALED | SafetyStatus.STALE_FRAME
    assert s.names() == "SPEED_SCALED|STALE_FRAME"
    assert SafetyStatus.OK.names() == "OK"
