"""Fault rows of the pose checks (servonet.workspace, on main from the workspace issue).

An arrival height below the table and a start pose below the floor are refused before anything
moves, with one line and the ReachabilityError exit code; a run that stops at the arrival height
far from the die ends ``arrived_off_target`` with exit code 3, its record ending on the zero
command and the TCP never below the table plane plus its clearance.
"""

from __future__ import annotations

import pytest
from faultlib import assert_one_line_error, assert_record_safe, run_cli, servo_overrides

from servonet.apps.servo import EXIT_NOT_REACHED

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

TABLE_FLOOR_MM = 5.0  # conf/workspace/default.yaml: table.z_mm 0 + clearance_mm 5


def _servo(tiny_policies, tmp_path, *overrides):
    return run_cli("servo", *servo_overrides(tiny_policies, tmp_path / "run"), *overrides, tmp_path=tmp_path)


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("control.arrival_z_mm=-50", "control.arrival_z_mm=-50 mm is below the table floor z = 5 mm"),
        ("start=[255,0,2,0,90,0]", "start [255.0, 0.0, 2.0] is below the floor"),
    ],
)
def test_a_pose_into_the_table_is_refused_before_anything_moves(tiny_policies, tmp_path, override, fragment):
    res = _servo(tiny_policies, tmp_path, override)
    assert_one_line_error(res, "ReachabilityError", fragment)
    assert not (tmp_path / "run").exists()  # refused before the rig opened


def test_an_arrival_far_from_the_die_is_not_reached_and_says_so(tiny_policies, tmp_path):
    res = _servo(tiny_policies, tmp_path, "die=[255,60,0]", "start=[255,-60,100,0,90,0]")  # 120 mm apart
    assert res.returncode == EXIT_NOT_REACHED, res.stderr[-2000:]
    assert "not reached" in res.stdout.strip().splitlines()[-1]
    steps = assert_record_safe(tmp_path / "run", "arrived_off_target")
    assert steps["tcp_z_mm"].min() >= TABLE_FLOOR_MM
