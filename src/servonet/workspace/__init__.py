"""Where the arm can go: reachability inside the Meca500's own ranges, with margins, away from singularities.

Public API::

    from servonet.workspace import WorkspaceConfig, approach_targets, check_targets, episode_floor

    floor = episode_floor(17.0, 3.0, cfg)  # the servo loop's lowest TCP z
    check_targets(approach_targets("servo", start, arrival, floor), cfg)  # before anything moves

    pose_reach(pose, cfg)  # one pose: joint, value, range, margin, condition number
    approach_reach(start, arrival, cfg)  # the straight line, IK seeded along it; singularity crossings
    reach_map(xs, ys, 17.0, [0, 90, 0], cfg, start_pose=base).largest_rectangle()

``servonet-workspace`` (:mod:`servonet.workspace.app`) draws the region.
"""

from servonet.workspace.approach import ApproachReach, Crossing, approach_reach, line_samples
from servonet.workspace.config import (
    ReachMapConfig,
    SingularityConfig,
    TablePlaneConfig,
    WorkspaceAppConfig,
    WorkspaceConfig,
)
from servonet.workspace.floor import Floor, check_arrival_height, episode_floor, table_floor
from servonet.workspace.preflight import Preflight, Target, approach_targets, check_targets, evaluate_targets
from servonet.workspace.reach import PoseReach, fmt_point, joint_margins_deg, pose_reach
from servonet.workspace.rectangle import Rectangle, largest_rectangle
from servonet.workspace.region import ReachMap, axis_samples, reach_map

__all__ = [
    "ApproachReach",
    "Crossing",
    "Floor",
    "PoseReach",
    "Preflight",
    "ReachMap",
    "ReachMapConfig",
    "Rectangle",
    "SingularityConfig",
    "TablePlaneConfig",
    "Target",
    "WorkspaceAppConfig",
    "WorkspaceConfig",
    "approach_reach",
    "approach_targets",
    "axis_samples",
    "check_arrival_height",
    "check_targets",
    "episode_floor",
    "evaluate_targets",
    "fmt_point",
    "joint_margins_deg",
    "largest_rectangle",
    "line_samples",
    "pose_reach",
    "reach_map",
    "table_floor",
]
