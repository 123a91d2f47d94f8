"""Mount calibration (teach) on the rig: the image correction that undoes the endoscope's mount.

Run after every (re)mount of the endoscope, like the IBVS teach step: the die is placed
under the TCP at z_a (sim: :meth:`servonet.rig.Rig.place_target`; real arm: the operator
is prompted), the TCP rises through the policy's reference heights
(:class:`~servonet.vision.ReferenceView`) and the die is found in the view at each;
the depth of the die plane follows from its area over the heights, and the shift
``reference - measured = a + b / Z`` per image axis is fitted
(:func:`~servonet.vision.mount.fit_mount_correction`). No camera model is used, so
the same routine runs on the simulated and the real arm.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

from servonet.evaluation.ibvs import die_view_at
from servonet.vision.mount import MountCorrection, depth_offset_mm, fit_mount_correction

if TYPE_CHECKING:
    from servonet.control.config import ControlConfig
    from servonet.rig import Rig
    from servonet.vision.reference import ReferenceView
    from servonet.workspace import Floor, Target

__all__ = [
    "calibrate_mount",
    "calibration_poses",
    "calibration_targets",
    "episode_mount_correction",
    "calibration_world",
]


def calibration_poses(goal_pose: np.ndarray, heights_mm: tuple[float, ...] | list[float]) -> list[np.ndarray]:
    """The views of the calibration: ``goal_pose`` (mm, deg) with its z set to each height (mm), in order."""
    out = []
    for h in heights_mm:
        pose = np.asarray(goal_pose, dtype=float).copy()
        pose[2] = float(h)
        out.append(pose)
    return out


def calibration_targets(
    goal_pose: np.ndarray, heights_mm: tuple[float, ...] | list[float], floor: Floor | None
) -> list[Target]:
    """The preflight targets of the goal and of every view (each a MoveLin from the one before)."""
    from servonet.workspace import Target

    poses = calibration_poses(goal_pose, heights_mm)
    targets = [Target("mount calibration goal", tuple(np.asarray(goal_pose, dtype=float)), floor=floor)]
    prev = np.asarray(goal_pose, dtype=float)
    for p in poses:
        targets.append(Target("mount calibration view", tuple(p), approach_from=tuple(prev), floor=floor))
        prev = p
    return targets


def calibrate_mount(
    rig: Rig,
    reference: ReferenceView,
    goal_pose: np.ndarray,
    settle_s: float,
    timeout_s: float,
) -> MountCorrection:
    """Measures the mount correction on the rig.

    MovePose to ``goal_pose`` (its z is z_a), places the die under the TCP, then MoveLin
    through the reference heights (``reference.heights_mm``, ascending) reading a view at
    each. Leaves the die in place and the arm at the last (highest) view.

    Args:
        rig: an open :class:`servonet.rig.Rig`.
        reference: the policy's goal view (``Policy.reference_view()``); its detector thresholds are used.
        goal_pose: (6,) TCP pose over the die position of the calibration, mm/deg.
        settle_s: time waited after each move before reading a frame, s.
        timeout_s: limit of each move, s.

    Raises:
        PolicyError: the die is not seen in a view, or did not shrink as the TCP rose.
    """
    goal_pose = np.asarray(goal_pose, dtype=float)
    rig.robot.move_pose(goal_pose)
    rig.robot.wait_idle(timeout_s)
    rig.place_target(float(goal_pose[0]), float(goal_pose[1]), 0.0)
    views = [
        die_view_at(
            rig, pose, reference.detect, settle_s, timeout_s, f"mount calibration: the view at z = {pose[2]:.1f} mm"
        )
        for pose in calibration_poses(goal_pose, reference.heights_mm)
    ]
    heights = np.asarray(reference.heights_mm)
    offset = depth_offset_mm(heights, np.array([f.area_px for f in views]))
    measured = np.array([[f.u_px, f.v_px] for f in views])
    return fit_mount_correction(heights, measured, reference.uv_px(), offset, rig.camera.size_hw)


def episode_mount_correction(
    rig: Rig,
    control: ControlConfig,
    goal_pose: np.ndarray,
    timeout_s: float,
    reference: ReferenceView | None,
    anchor_xy_mm: tuple[float, float] | None = None,
) -> MountCorrection | None:
    """The correction an evaluation episode's frames get.

    Calibrated on ``rig`` against ``reference`` when one is given (the baseline calibrates),
    else ``control.mount_correction``'s file (checked against the camera), else None. On the
    simulated rig the calibration sees only the episode's mount (room light, table, die,
    camera and clutter nominal: a user calibrates in a lit, clear cell right after mounting);
    the episode's whole world is set again afterwards, its clutter around ``anchor_xy_mm``.
    """
    if reference is None:
        if not control.mount_correction:
            return None
        correction = MountCorrection.load(control.mount_correction)
        correction.check_camera(rig.camera.size_hw, f"control.mount_correction={control.mount_correction}")
        return correction
    with calibration_world(rig, anchor_xy_mm):
        return calibrate_mount(rig, reference, goal_pose, control.dt_s, timeout_s)


@contextmanager
def calibration_world(rig: Rig, anchor_xy_mm: tuple[float, float] | None, mount: bool = True) -> Iterator[None]:
    """The cell a user calibrates (or teaches IBVS) in, then the episode's whole world back.

    Simulated rig: only the episode's mount (``mount``; else the nominal mount) with room light,
    table, die, camera and clutter nominal (a lit, clear cell right after mounting); afterwards
    the episode's world is set again, its clutter around ``anchor_xy_mm``. Real rig: as it is.
    """
    if rig.world is None:
        yield
        return
    from servonet.sim.variation import Variation

    episode_world = rig.world.variation
    rig.world.set_variation(Variation(seed=episode_world.seed, mount=episode_world.mount if mount else None))
    try:
        yield
    finally:
        rig.world.set_variation(episode_world, anchor_xy_mm)
