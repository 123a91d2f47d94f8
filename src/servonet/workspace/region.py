"""The reachable arrival region: every sample of a table grid checked at one height and orientation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from servonet.kinematics import MECA500, ArmModel, inverse_kinematics
from servonet.workspace.approach import approach_reach
from servonet.workspace.config import WorkspaceConfig
from servonet.workspace.floor import Floor
from servonet.workspace.reach import PoseReach, pose_reach
from servonet.workspace.rectangle import Rectangle, largest_rectangle

__all__ = ["ReachMap", "axis_samples", "reach_map"]


def axis_samples(lo_mm: float, hi_mm: float, step_mm: float) -> np.ndarray:
    """Samples from ``lo`` to ``hi`` (both included when ``hi - lo`` is a multiple of the step), mm."""
    n = int(np.floor((hi_mm - lo_mm) / step_mm + 1e-9)) + 1
    return lo_mm + step_mm * np.arange(n)


@dataclass(frozen=True)
class ReachMap:
    """Verdicts over a table grid at one arrival height.

    Attributes:
        xs_mm: (nx,) sample x, mm.
        ys_mm: (ny,) sample y, mm.
        z_mm: the arrival height, mm.
        orientation_deg: (3,) the TCP orientation, deg.
        ok: (ny, nx) bool, usable arrival.
        margin_deg: (ny, nx) distance of the joint nearest its range end, deg (nan without a solution).
        joint: (ny, nx) 1-based joint nearest (or past) its range end, 0 without one.
        kind: (ny, nx) the verdict kind (``ok``, ``joint_range``, ``joint_margin``, ...).
        approach_from: (6,) the start every sample was approached from, or None (arrival only).
    """

    xs_mm: np.ndarray
    ys_mm: np.ndarray
    z_mm: float
    orientation_deg: np.ndarray
    ok: np.ndarray
    margin_deg: np.ndarray
    joint: np.ndarray
    kind: np.ndarray
    approach_from: np.ndarray | None = None

    def largest_rectangle(self) -> Rectangle | None:
        """The largest axis-aligned block of usable samples."""
        return largest_rectangle(self.ok, self.xs_mm, self.ys_mm)

    def inside(self, x_mm: tuple[float, float], y_mm: tuple[float, float]) -> np.ndarray:
        """(ny, nx) bool: samples inside the rectangle ``x_mm`` x ``y_mm``."""
        xs, ys = self.xs_mm[None, :], self.ys_mm[:, None]
        tol = 1e-9
        return (xs >= x_mm[0] - tol) & (xs <= x_mm[1] + tol) & (ys >= y_mm[0] - tol) & (ys <= y_mm[1] + tol)


def _verdict(
    pose: np.ndarray,
    cfg: WorkspaceConfig,
    arm: ArmModel,
    seed: np.ndarray,
    start: np.ndarray | None,
    floor: Floor | None,
) -> PoseReach:
    if start is None:
        return pose_reach(pose, cfg, arm, seed, floor)
    line = approach_reach(start, pose, cfg, arm, seed)
    if line.failed is not None:
        return line.failed
    return pose_reach(pose, cfg, arm, seed, floor)


def reach_map(
    xs_mm: np.ndarray,
    ys_mm: np.ndarray,
    z_mm: float,
    orientation_deg: ArrayLike,
    cfg: WorkspaceConfig,
    arm: ArmModel = MECA500,
    start_pose: ArrayLike | None = None,
    approach: bool = False,
    floor: Floor | None = None,
) -> ReachMap:
    """Checks the arrival pose ``[x, y, z, *orientation]`` at every sample.

    Args:
        xs_mm: sample x coordinates, mm.
        ys_mm: sample y coordinates, mm.
        z_mm: arrival height, mm.
        orientation_deg: (3,) ``[alpha, beta, gamma]``, deg.
        cfg: margins, singularity threshold, approach step.
        arm: the arm model.
        start_pose: (6,) where the approaches start; the arrival IK is seeded with
            its joints (as after the line), or with ``cfg.seed_joints_deg`` when None.
        approach: also check the straight line from ``start_pose`` to each sample.
        floor: lowest TCP z allowed (None: not checked).
    """
    xs, ys = np.asarray(xs_mm, dtype=float), np.asarray(ys_mm, dtype=float)
    orientation = np.asarray(orientation_deg, dtype=float)
    seed = np.asarray(cfg.seed_joints_deg, dtype=float)
    start: np.ndarray | None = None if start_pose is None else np.asarray(start_pose, dtype=float)
    if start is not None:
        seed = inverse_kinematics(start, seed, arm)
    shape = (ys.size, xs.size)
    ok = np.zeros(shape, dtype=bool)
    margin = np.full(shape, np.nan)
    joint = np.zeros(shape, dtype=int)
    kind = np.empty(shape, dtype=object)
    for iy, y in enumerate(ys):
        for ix, x in enumerate(xs):
            pose = np.array([x, y, z_mm, *orientation])
            r = _verdict(pose, cfg, arm, seed, start if approach else None, floor)
            ok[iy, ix], margin[iy, ix], kind[iy, ix] = r.ok, r.margin_deg, r.kind
            joint[iy, ix] = r.joint or 0
    return ReachMap(xs, ys, float(z_mm), orientation, ok, margin, joint, kind, start if approach else None)
