"""The one check every app runs before the arm moves: :func:`check_targets`.

Callers describe what they will do as :class:`Target` s — a pose the arm is
sent to, optionally reached along the straight line from another pose
(MoveLin, the servo approach) and with the floor it must stay above — and
hand them all to :func:`check_targets` before the first motion::

    targets = approach_targets("placement 3", start_pose, arrival_pose, floor)
    check_targets(targets, workspace_cfg)  # ReachabilityError naming the point, joint and range

Every target is checked (identical checks once); a refusal names the first
unusable one and how many others were refused. Singularity crossings on a
line are logged as warnings and returned (see :mod:`servonet.workspace.approach`).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from servonet.errors import ReachabilityError
from servonet.kinematics import MECA500, ArmModel
from servonet.workspace.approach import ApproachReach, approach_reach
from servonet.workspace.config import WorkspaceConfig
from servonet.workspace.floor import Floor
from servonet.workspace.reach import PoseReach, fmt_point, pose_reach

__all__ = ["Preflight", "Target", "approach_targets", "check_targets", "evaluate_targets"]

log = logging.getLogger("servonet.workspace")


@dataclass(frozen=True)
class Target:
    """A pose the arm will be sent to.

    Attributes:
        label: what it is, for messages (``"coarse grid cell (0, 3) arrival"``).
        pose: (6,) ``[x, y, z, a, b, g]``, mm and deg.
        approach_from: (6,) the pose it is reached from along a straight line, or None.
        floor: the lowest TCP z allowed there, or None (not checked).
    """

    label: str
    pose: tuple[float, ...]
    approach_from: tuple[float, ...] | None = None
    floor: Floor | None = None


@dataclass
class Preflight:
    """What :func:`check_targets` found (when it did not refuse).

    Attributes:
        checked: number of targets.
        warnings: singularity crossings, one line each.
        worst_label: the target nearest a joint range end.
        worst: its verdict (joint, value, range, margin).
    """

    checked: int = 0
    warnings: list[str] = field(default_factory=list)
    worst_label: str = ""
    worst: PoseReach | None = None

    def describe(self) -> str:
        """One line: how many targets, the smallest margin and where."""
        if self.worst is None:
            return f"{self.checked} targets checked"
        w = self.worst
        lo, hi = w.range_deg or (float("nan"), float("nan"))
        return (
            f"{self.checked} targets inside the ranges; smallest margin {w.margin_deg:.1f} deg: "
            f"J{w.joint} = {w.value_deg:.1f} deg of [{lo:g}, {hi:g}] at {self.worst_label} {fmt_point(w.pose)}"
        )


def approach_targets(
    label: str,
    start_pose: Sequence[float] | np.ndarray,
    arrival_pose: Sequence[float] | np.ndarray,
    floor: Floor | None,
) -> list[Target]:
    """The start pose and the arrival pose reached from it along a line, both above ``floor``."""
    start = tuple(float(v) for v in start_pose)
    return [
        Target(f"{label} start", start, floor=floor),
        Target(f"{label} arrival", tuple(float(v) for v in arrival_pose), approach_from=start, floor=floor),
    ]


def _key(pose: ArrayLike, floor: Floor | None) -> tuple:
    return (tuple(np.round(np.asarray(pose, dtype=float), 6)), None if floor is None else floor.z_mm)


def evaluate_targets(
    targets: Sequence[Target],
    cfg: WorkspaceConfig,
    arm: ArmModel = MECA500,
    seed_deg: np.ndarray | None = None,
) -> tuple[Preflight, list[ReachabilityError]]:
    """Checks every target without raising: the report and one error per unusable target (in order).

    Args: as :func:`check_targets`.
    """
    seed = np.asarray(cfg.seed_joints_deg if seed_deg is None else seed_deg, dtype=float)
    poses: dict[tuple, PoseReach] = {}
    lines: dict[tuple, ApproachReach] = {}
    errors: list[ReachabilityError] = []
    report = Preflight(checked=len(targets))
    for t in targets:
        key = _key(t.pose, t.floor)
        if key not in poses:
            poses[key] = pose_reach(np.array(t.pose), cfg, arm, seed, t.floor)
        r = poses[key]
        if not r.ok:
            errors.append(r.error(t.label))
            continue
        if t.approach_from is not None:
            key = (_key(t.approach_from, None), _key(t.pose, None))
            if key not in lines:
                lines[key] = approach_reach(np.array(t.approach_from), np.array(t.pose), cfg, arm, seed)
                report.warnings += [
                    f"{t.label}: the approach {fmt_point(t.approach_from)} -> {fmt_point(t.pose)} {c.describe()}"
                    for c in lines[key].crossings
                ]
            if not lines[key].ok:
                errors.append(lines[key].error(t.label))
                continue
        if report.worst is None or r.margin_deg < report.worst.margin_deg:
            report.worst, report.worst_label = r, t.label
    return report, errors


def check_targets(
    targets: Sequence[Target],
    cfg: WorkspaceConfig,
    arm: ArmModel = MECA500,
    seed_deg: np.ndarray | None = None,
) -> Preflight:
    """Checks every target; refuses if any is unusable. Logs singularity crossings as warnings.

    Args:
        targets: what the arm will be sent to.
        cfg: the workspace (floor, margins, singularity threshold, approach step).
        arm: the arm model (the Meca500's own ranges).
        seed_deg: (6,) the joints the arm is at (IK seed), deg; default ``cfg.seed_joints_deg``.

    Returns:
        The crossings found and the smallest margin.

    Raises:
        ReachabilityError: the first unusable target, naming its point, joint,
            value and range, and how many targets were refused.
    """
    report, errors = evaluate_targets(targets, cfg, arm, seed_deg)
    for w in report.warnings:
        log.warning("%s", w)
    if errors:
        first = errors[0]
        more = (
            f" ({len(errors)} of {len(targets)} targets refused, the first shown; "
            "servonet-workspace maps the reachable region)"
            if len(errors) > 1
            else ""
        )
        raise ReachabilityError(
            f"{first}{more}; nothing was moved", first.point, first.joint, first.value_deg, first.range_deg
        )
    return report
