"""servonet.workspace: reachability inside the Meca500's own ranges, with independent oracles.

Oracles: the joint ranges are checked here directly on IK solutions of an arm
whose ranges are opened wide (test-only), singularities on the Jacobian's own
SVD, rectangles by brute force over every block of samples.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import replace

import numpy as np
import pytest

from servonet.errors import ConfigError, JointLimitError, KinematicsError, ReachabilityError
from servonet.kinematics import MECA500, forward_kinematics, geometric_jacobian, inverse_kinematics
from servonet.workspace import (
    SingularityConfig,
    TablePlaneConfig,
    Target,
    WorkspaceConfig,
    approach_reach,
    approach_targets,
    axis_samples,
    check_arrival_height,
    check_targets,
    episode_floor,
    largest_rectangle,
    line_samples,
    pose_reach,
    reach_map,
    table_floor,
)

CFG = WorkspaceConfig()
BASE = np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0])
# Test-only: the same arm with every range opened to +-359 deg (J6 kept), to read the joint a pose needs.
WIDE = replace(MECA500, joint_limits_deg=np.array([[-359.0, 359.0]] * 5 + [[-36000.0, 36000.0]]))


def _at(x, y, z=17.0):
    return np.array([x, y, z, 0.0, 90.0, 0.0])


def test_the_thesis_arrival_is_refused_with_the_joint_its_value_and_range():
    r = pose_reach(_at(225.0, 0.0), CFG)
    assert not r.ok and r.kind == "joint_range" and r.joint == 5 and r.range_deg == (-115.0, 115.0)
    q_wide = inverse_kinematics(_at(225.0, 0.0), np.zeros(6), WIDE)
    assert r.value_deg == pytest.approx(q_wide[4], abs=1e-6) and q_wide[4] < -115.0
    msg = str(r.error("arrival"))
    assert msg == "arrival [225.0, 0.0, 17.0] needs J5 = -116.9 deg, outside its range [-115, 115] (margin 1 deg)"
    with pytest.raises(JointLimitError) as ei:
        inverse_kinematics(_at(225.0, 0.0), np.zeros(6))
    assert ei.value.joint == 5 and ei.value.range_deg == (-115.0, 115.0) and "J5 = -116.9 deg" in str(ei.value)


def test_joint_margin_refuses_a_pose_inside_the_range_but_too_near_its_end():
    # x = 229: q5 = -114.87, inside +-115 but within the 1 deg margin; x = 235: q5 = -112.0, 3 deg inside
    near = pose_reach(_at(229.0, 0.0), CFG)
    assert not near.ok and near.kind == "joint_margin" and near.joint == 5
    assert near.margin_deg == pytest.approx(115.0 + near.value_deg) and 0 < near.margin_deg < 1.0
    assert "within 1 deg of its range [-115, 115]" in near.message
    assert pose_reach(_at(229.0, 0.0), WorkspaceConfig(joint_margin_deg=0.0)).ok
    ok = pose_reach(_at(235.0, 0.0), CFG)
    assert ok.ok and ok.joint == 5 and ok.value_deg == pytest.approx(-112.0, abs=0.05)


def test_singular_pose_refused_on_the_unit_consistent_condition_number():
    pose = _at(255.0, 0.0, 252.5)  # q5 ~ -0.06 deg on the descent from z = 300
    r = pose_reach(pose, CFG)
    jac = geometric_jacobian(r.q_deg)
    jac[:3] /= 100.0
    sv = np.linalg.svd(jac, compute_uv=False)
    assert r.kappa == pytest.approx(sv[0] / sv[-1], rel=1e-9) and r.kappa > 1e3
    assert not r.ok and r.kind == "singular" and "J5 = -0.1 deg" in r.message
    assert pose_reach(pose, CFG, check_singularity=False).ok
    loose = WorkspaceConfig(singularity=SingularityConfig(max_condition_number=1e6))
    assert pose_reach(pose, loose).ok
    assert pose_reach(BASE, CFG).kappa < 30.0  # the base pose is well conditioned (~26)


def test_out_of_reach_and_floor():
    assert pose_reach(_at(600.0, 0.0), CFG).kind == "out_of_reach"
    floor = table_floor(CFG)
    assert floor.z_mm == 5.0
    r = pose_reach(_at(255.0, 0.0, 2.0), CFG, floor=floor)
    assert r.kind == "floor" and "below the floor z = 5 mm" in r.message


def test_floor_is_the_higher_of_arrival_minus_margin_and_the_table():
    assert episode_floor(17.0, 3.0, CFG).z_mm == 14.0
    assert episode_floor(-50.0, 3.0, CFG).z_mm == 5.0
    raised = WorkspaceConfig(table=TablePlaneConfig(z_mm=12.0, clearance_mm=4.0))
    assert episode_floor(17.0, 3.0, raised).z_mm == 16.0
    with pytest.raises(ReachabilityError, match=r"control.arrival_z_mm=-50 mm is below the table floor z = 5 mm"):
        check_arrival_height(-50.0, CFG)
    check_arrival_height(5.0, CFG)


def test_approach_follows_the_branch_and_reports_the_q5_crossing(caplog):
    start, arrival = _at(255.0, 0.0, 300.0), _at(255.0, 0.0, 17.0)
    line = approach_reach(start, arrival, CFG)
    assert line.ok and len(line.crossings) == 1
    c = line.crossings[0]
    assert 240.0 < c.pose[2] < 265.0 and abs(c.q5_deg) < 3.0
    # the IK along the line is continuous (no joint moves more than a few deg per 5 mm)
    assert np.abs(np.diff(line.q_deg, axis=0)).max() < 10.0
    assert line.q_deg[0][4] > 25.0 and line.q_deg[-1][4] < -100.0  # q5 changes sign on the way down
    for q, pose in zip(line.q_deg, line_samples(start, arrival, CFG.approach_step_mm), strict=True):
        np.testing.assert_allclose(forward_kinematics(q)[:3, 3], pose[:3], atol=1e-6)
    with caplog.at_level(logging.WARNING, logger="servonet.workspace"):
        report = check_targets(approach_targets("z300", start, arrival, table_floor(CFG)), CFG)
    assert len(report.warnings) == 1 and "crosses a singularity" in caplog.text  # warned, not refused


def test_approach_beside_the_wrist_singularity_may_leave_it_in_the_arrivals_branch():
    # From z = 300 to a die off the start's axis the line passes beside J5 = 0: in the branch it came in
    # with, J4 swings toward its -170 deg end; the wrist can leave the singular zone in the other branch.
    start, arrival = _at(255.0, 0.0, 300.0), _at(242.6, 26.2, 17.0)
    line = approach_reach(start, arrival, CFG)
    assert line.ok and len(line.crossings) == 1 and line.crossings[0].kappa > CFG.singularity.max_condition_number
    assert abs(line.q_deg[-1][3]) < 30.0  # arrives with J4 near 0, not near -170
    no_zone = WorkspaceConfig(singularity=SingularityConfig(max_condition_number=1e9))
    followed = approach_reach(start, arrival, no_zone)  # follow the incoming branch all the way: J4 swings away
    assert not followed.ok and followed.failed.kind == "branch_change" and followed.failed.joint in (4, 6)
    assert f"J{followed.failed.joint} jumps" in followed.message


def test_approach_refused_where_the_line_leaves_the_margin():
    line = approach_reach(BASE, _at(229.5, 0.0), CFG)
    assert not line.ok and line.failed.joint == 5
    with pytest.raises(ReachabilityError, match=r"cell: the approach \[255.0, 0.0, 190.0\] -> \[229.5, 0.0, 17.0\]"):
        raise line.error("cell")


def test_check_targets_names_the_first_refusal_and_counts_the_rest():
    floor = table_floor(CFG)
    targets = [
        Target("a", tuple(_at(255.0, 0.0)), floor=floor),
        Target("b", tuple(_at(225.0, 0.0)), floor=floor),
        Target("c", tuple(_at(215.0, 0.0)), approach_from=tuple(BASE), floor=floor),
        Target("d", tuple(_at(255.0, 0.0, 1.0)), floor=floor),
    ]
    with pytest.raises(ReachabilityError) as ei:
        check_targets(targets, CFG)
    e = ei.value
    assert isinstance(e, KinematicsError) and e.joint == 5 and e.range_deg == (-115.0, 115.0)
    assert str(e).startswith("b [225.0, 0.0, 17.0] needs J5 = -116.9 deg, outside its range [-115, 115]")
    assert "(3 of 4 targets refused" in str(e) and str(e).endswith("nothing was moved")
    report = check_targets(targets[:1], CFG)
    assert report.worst.joint == 5 and report.worst_label == "a"


def _brute_rectangle(ok, xs, ys):
    best = -1.0
    for iy0, iy1 in itertools.combinations_with_replacement(range(len(ys)), 2):
        for ix0, ix1 in itertools.combinations_with_replacement(range(len(xs)), 2):
            if ok[iy0 : iy1 + 1, ix0 : ix1 + 1].all():
                best = max(best, (xs[ix1] - xs[ix0]) * (ys[iy1] - ys[iy0]))
    return best


def test_largest_rectangle_matches_brute_force_on_random_maps():
    rng = np.random.default_rng(7)
    for trial in range(40):
        ny, nx = rng.integers(1, 8, size=2)
        ok = rng.random((ny, nx)) < rng.uniform(0.4, 0.95)
        xs = np.cumsum(rng.uniform(0.5, 3.0, nx))
        ys = np.cumsum(rng.uniform(0.5, 3.0, ny))
        rect = largest_rectangle(ok, xs, ys)
        brute = _brute_rectangle(ok, xs, ys)
        if not ok.any():
            assert rect is None
            continue
        assert rect.area_mm2 == pytest.approx(brute), trial
        inside = (xs[None, :] >= rect.x_mm[0]) & (xs[None, :] <= rect.x_mm[1])
        inside = inside & (ys[:, None] >= rect.y_mm[0]) & (ys[:, None] <= rect.y_mm[1])
        assert ok[inside].all()


def test_reach_map_agrees_with_an_independent_range_check():
    xs, ys = axis_samples(205.0, 245.0, 5.0), axis_samples(-60.0, 60.0, 15.0)
    m = reach_map(xs, ys, 17.0, [0.0, 90.0, 0.0], CFG, start_pose=BASE)
    q_base = inverse_kinematics(BASE, np.zeros(6))
    lim = MECA500.joint_limits_deg
    for iy, y in enumerate(ys):
        for ix, x in enumerate(xs):
            q = inverse_kinematics(_at(x, y), q_base, WIDE)  # the branch the arm would follow, ranges ignored
            inside = np.all(q >= lim[:, 0] + CFG.joint_margin_deg) and np.all(q <= lim[:, 1] - CFG.joint_margin_deg)
            assert m.ok[iy, ix] == inside, (x, y, q)
    assert not m.ok.all() and m.ok.any()  # the band around y = 0 for x < ~230 is out, the rest in
    assert m.ok[:, xs >= 235.0].all()


def test_config_ranges_are_validated():
    with pytest.raises(ConfigError, match=r"WorkspaceConfig.joint_margin_deg=-1"):
        WorkspaceConfig(joint_margin_deg=-1.0)
    with pytest.raises(ConfigError, match=r"TablePlaneConfig.clearance_mm=-2"):
        TablePlaneConfig(clearance_mm=-2.0)
    with pytest.raises(ConfigError, match=r"seed_joints_deg\[4\]=130.0 \(J5\)"):
        WorkspaceConfig(seed_joints_deg=[0.0, 0.0, 0.0, 0.0, 130.0, 0.0])
    with pytest.raises(ConfigError, match=r"max_condition_number"):
        SingularityConfig(max_condition_number=1.0)
