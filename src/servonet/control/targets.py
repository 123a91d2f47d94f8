"""What an episode will move to, as workspace targets: the start pose and the arrival over each die position.

:func:`episode_targets` is what ``servonet-servo`` checks before it opens the
rig, what :func:`~servonet.control.episode.run_episode` checks before its first
motion and what evaluation checks for every placement before the first
episode; :func:`servonet.workspace.check_targets` does the checking. The
arrival pose is the die's xy at z_a with the start's orientation, reached
along the straight line from the start (the servo loop's approach); for a loop that servoes
the yaw (a policy trained with rotation) also turned to the die's faces (its yaw folded into
[-45, 45) from the start's), the pose the loop then ends in.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from servonet.control.config import ControlConfig
from servonet.kinematics import fold_yaw_deg, yawed_pose
from servonet.workspace import Floor, Target, WorkspaceConfig, check_arrival_height, episode_floor

__all__ = ["arrival_over", "episode_floor_of", "episode_targets"]


def episode_floor_of(cfg: ControlConfig, workspace: WorkspaceConfig) -> Floor:
    """The loop's lowest TCP z: the higher of z_a minus the safety margin and the table floor."""
    return episode_floor(cfg.arrival_z_mm, cfg.safety.z_floor_margin_mm, workspace)


def arrival_over(
    die_xy_mm: Sequence[float] | np.ndarray, cfg: ControlConfig, orientation_deg: Sequence[float]
) -> np.ndarray:
    """(6,) the arrival pose over a die at ``(x, y)`` mm: z_a and the given orientation (deg)."""
    return np.array([float(die_xy_mm[0]), float(die_xy_mm[1]), cfg.arrival_z_mm, *map(float, orientation_deg)])


def episode_targets(
    prefix: str,
    start_pose: Sequence[float] | np.ndarray | None,
    dies_xy_mm: Sequence[Sequence[float] | np.ndarray],
    cfg: ControlConfig,
    workspace: WorkspaceConfig,
    current_pose: Sequence[float] | np.ndarray | None = None,
    die_yaw_deg: float | None = None,
) -> list[Target]:
    """The targets of one episode.

    Args:
        prefix: label prefix, e.g. ``"placements.csv row 3: "`` (``""`` for a single run).
        start_pose: (6,) the pose the arm is sent to first, mm and deg; None: it starts where it is.
        dies_xy_mm: die positions ``(x, y)`` the loop may end over (the placement, then scripted moves).
        cfg: the loop (z_a, safety margin).
        workspace: table plane and clearance.
        current_pose: (6,) where the arm is, when ``start_pose`` is None (the approach starts there).
        die_yaw_deg: the die's yaw as it will lie, deg, when the loop servoes the yaw: each arrival
            is checked turned to its faces too; None: the start's orientation only.

    Returns:
        The start pose (when given) and one arrival per die position, each reached along the line
        from the start (or the current pose), all above the episode floor; no arrivals when
        neither is known.

    Raises:
        ReachabilityError: z_a itself is below the table floor.
    """
    check_arrival_height(cfg.arrival_z_mm, workspace)
    floor = episode_floor_of(cfg, workspace)
    start = start_pose if start_pose is not None else current_pose
    targets = []
    if start_pose is not None:
        targets.append(Target(f"{prefix}start", tuple(float(v) for v in start_pose), floor=floor))
    if start is None:
        return targets  # where the arm starts is known only once the rig is open (run_episode checks then)
    origin = tuple(float(v) for v in start)
    for k, xy in enumerate(dies_xy_mm):
        label = f"{prefix}arrival" if k == 0 else f"{prefix}arrival after die move {k}"
        targets.append(Target(label, tuple(arrival_over(xy, cfg, origin[3:])), approach_from=origin, floor=floor))
        if die_yaw_deg is not None:
            turn = float(fold_yaw_deg(die_yaw_deg))  # from the working orientation, as the loop turns
            turned = yawed_pose(arrival_over(xy, cfg, origin[3:]), turn)
            targets.append(
                Target(f"{label} turned {turn:.1f} deg to the die", tuple(turned), approach_from=origin, floor=floor)
            )
    return targets
