"""One grid-scan trajectory on a rig: thesis §4.1.1 steps 3–6, recorded into a stage folder.

MovePose to the hover pose at z_a over the cell, place the die there (sim:
the world places it; real: the rig's operator step) or clear it for a blank
trajectory, draw this trajectory's world from its ``world_seed`` (sim:
``world.randomize``; the camera's noise is reseeded too, so a trajectory's
frames do not depend on the ones before), MovePose back to the base pose, SetCartLinVel, MoveLin to the
arrival pose, and while it moves, every T_l on the rig's clock: read a frame,
the TCP velocity (GetRtCartVel), pose and joints; label =
``normalize_twist(v, η1, η2)`` (zero for blank trajectories). With rotation
(``grid.yaw_range_deg`` > 0) the hover/arrival and base poses carry the plan's yaws, so the
MoveLin turns the tool about base z and GetRtCartVel's wz carries the turn; on the sim the
die's yaw as it lies is checked against the plan's arrival yaw before the MoveLin. Only the Robot,
Camera and Clock protocols of :class:`servonet.rig.Rig` are used, so the real
robot plugs in unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from omegaconf import DictConfig

from servonet.data.config import GridConfig
from servonet.data.format import JOINT_COLUMNS, POSE_COLUMNS, TWIST_COLUMNS
from servonet.data.grid import DIE_SYMMETRY_DEG, Trajectory, start_pose, trajectory_arrival
from servonet.data.writer import StageWriter
from servonet.errors import DatasetError
from servonet.kinematics import fold_yaw_deg
from servonet.twist import normalize_twist

if TYPE_CHECKING:
    from servonet.rig import Rig

__all__ = ["record_trajectory", "describe_rig"]


def describe_rig(rig: Rig) -> dict:
    """What meta.json records about the rig: frame size, intrinsics, sim or real."""
    world = rig.world
    intrinsics = world.intrinsics if world is not None else getattr(rig.camera, "intrinsics", None)
    size_hw = [int(v) for v in rig.camera.size_hw]
    return {
        "image_hw": size_hw,
        "camera": {"size_hw": size_hw, "intrinsics": intrinsics},
        "world": "sim" if world is not None else "real",
    }


def _check_arrival_yaw(rig: Rig, grid: GridConfig, traj: Trajectory) -> None:
    """DatasetError unless the die lies parallel to the plan's arrival yaw (sim, with rotation)."""
    lying = None if rig.world is None or traj.blank else rig.world.die_yaw_deg()
    if grid.yaw_range_deg <= 0 or lying is None:
        return
    off = float(fold_yaw_deg(lying - traj.arrival_yaw_deg, DIE_SYMMETRY_DEG))
    if abs(off) > 1e-6:
        raise DatasetError(
            f"trajectory {traj.trajectory}: the die lies at yaw {lying:.4f} deg, {off:.4f} deg off the plan's "
            f"arrival yaw {traj.arrival_yaw_deg:.4f} deg (mod {DIE_SYMMETRY_DEG:g}): the plan's drawn die yaw "
            "differs from the world's; collect with the world config the plan was made with"
        )


def record_trajectory(
    rig: Rig, cfg: DictConfig, grid: GridConfig, traj: Trajectory, stage: Path, on_frame: Callable[[], None]
) -> tuple[int, dict | None]:
    """Drives one approach and writes its frames and rows into ``stage``.

    Args:
        rig: an open, activated and homed rig.
        cfg: the collection config (:class:`~servonet.data.config.CollectConfig`: timeouts,
            PNG settings).
        grid: the scan.
        traj: the trajectory of the plan.
        stage: new folder for this trajectory's frames (see :class:`StageWriter`).
        on_frame: called after each captured frame (progress, liveness checks).

    Returns:
        ``(frames written, the world drawn for it (sim; ``Variation.as_dict``) or None)``.

    Raises:
        DatasetError: a move did not finish within ``cfg.move_timeout_s``, or writing failed.
    """
    robot, clock = rig.robot, rig.clock
    base = start_pose(grid, traj.start_yaw_deg)
    arrival = trajectory_arrival(grid, traj)
    robot.move_pose(arrival)  # hover pose at z_a over the die's place
    robot.wait_idle(cfg.move_timeout_s)
    if traj.blank:
        rig.clear_target()
    else:
        rig.place_target(traj.die_x_mm, traj.die_y_mm, traj.die_yaw_deg)
    variation = None  # sim: this trajectory's world, drawn from its seed (nominal when no factor is on)
    if rig.world is not None:
        variation = rig.world.vary(traj.world_seed, anchor_xy_mm=(traj.die_x_mm, traj.die_y_mm))
        _check_arrival_yaw(rig, grid, traj)
    robot.move_pose(base)
    robot.wait_idle(cfg.move_timeout_s)
    with StageWriter(stage, cfg.png_compression, cfg.png_filter, cfg.writer_queue) as writer:
        robot.set_cart_lin_vel(grid.speed_mm_s)
        robot.move_lin(arrival)
        t_start = clock.now()
        t_next = t_start + grid.log_period_s
        while True:
            clock.sleep(t_next - clock.now())
            t_next = max(t_next + grid.log_period_s, clock.now())  # a late tick (real rig) is not caught up
            if robot.is_idle():
                break
            if clock.now() - t_start > cfg.move_timeout_s:
                raise DatasetError(
                    f"trajectory {traj.trajectory}: MoveLin did not finish within {cfg.move_timeout_s} s"
                )
            frame = rig.camera.read()
            twist = np.asarray(robot.cart_vel(), dtype=float)
            pose = np.asarray(robot.pose(), dtype=float)
            q = np.asarray(robot.joints_deg(), dtype=float)
            label = np.zeros(6) if traj.blank else normalize_twist(twist, grid.eta_linear_mm_s, grid.eta_angular_deg_s)
            values = {f"v_task_{i + 1}": label[i] for i in range(6)}
            values.update(
                trajectory=traj.trajectory,
                cell_row=traj.cell_row,
                cell_col=traj.cell_col,
                t_s=frame.t_s - t_start,
                blank=int(traj.blank),
            )
            for names, vec in ((POSE_COLUMNS, pose), (TWIST_COLUMNS, twist), (JOINT_COLUMNS, q)):
                values.update(zip(names, vec, strict=True))
            writer.put(frame.image, values)
            on_frame()
        n = writer.close()
    if traj.blank:
        rig.clear_target()
    return n, variation
