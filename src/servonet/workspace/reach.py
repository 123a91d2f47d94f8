"""Whether one TCP pose is usable: reachable inside the joint ranges with a margin, away from singularities.

:func:`pose_reach` solves the IK the way the arm does (closed form, the branch
nearest the seed inside the Meca500's own ranges), then asks that every joint
keep ``joint_margin_deg`` from its range ends, that the TCP stay above the
floor, and (optionally) that the condition number of the unit-consistent
Jacobian stay below ``singularity.max_condition_number``. The answer names the
joint, its value and its range; :meth:`PoseReach.error` turns a refusal into a
:class:`~servonet.errors.ReachabilityError` with that message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from servonet.errors import JointLimitError, ReachabilityError, UnreachableError
from servonet.kinematics import (
    MECA500,
    ArmModel,
    condition_number,
    geometric_jacobian,
    inverse_kinematics,
    unit_consistent_jacobian,
)
from servonet.workspace.config import WorkspaceConfig
from servonet.workspace.floor import Floor

__all__ = ["PoseReach", "fmt_point", "joint_margins_deg", "pose_reach"]

_WRIST_NOTE_DEG = 15.0  # below this |J5| a singular pose is the wrist's (J5 = 0)


def fmt_point(pose: ArrayLike) -> str:
    """``[x, y, z]`` of a pose, mm with one decimal."""
    return "[" + ", ".join(f"{float(v):.1f}" for v in np.asarray(pose, dtype=float)[:3]) + "]"


def _fmt_range(lo: float, hi: float) -> str:
    return f"[{lo:g}, {hi:g}]"


def joint_margins_deg(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """(6,) distance of each joint to the nearer end of its range, deg (negative: outside)."""
    q = np.asarray(q_deg, dtype=float)
    lim = arm.joint_limits_deg
    return np.minimum(q - lim[:, 0], lim[:, 1] - q)


@dataclass(frozen=True)
class PoseReach:
    """The verdict on one pose.

    Attributes:
        pose: (6,) the pose checked, mm and deg.
        ok: usable.
        kind: ``ok`` | ``out_of_reach`` | ``joint_range`` | ``joint_margin`` | ``singular`` | ``floor``
            (``branch_change`` on an approach line).
        message: why not (names the joint, value and range), "" when ok.
        q_deg: (6,) the IK solution (the closest one for ``joint_range``), or None.
        joint: 1-based joint at fault (or the one nearest its range end when ok), or None.
        value_deg: that joint's angle, deg.
        range_deg: that joint's ``(min, max)``, deg.
        margin_deg: that joint's distance to its range end, deg (negative outside).
        kappa: condition number of the unit-consistent Jacobian (nan without a solution).
    """

    pose: np.ndarray
    ok: bool
    kind: str = "ok"
    message: str = ""
    q_deg: np.ndarray | None = None
    joint: int | None = None
    value_deg: float | None = None
    range_deg: tuple[float, float] | None = None
    margin_deg: float = float("nan")
    kappa: float = float("nan")

    @property
    def q(self) -> np.ndarray:
        """(6,) the IK solution, deg (for verdicts that have one).

        Raises:
            ReachabilityError: the verdict has no solution (out of reach, below the floor).
        """
        if self.q_deg is None:
            raise self.error("pose")
        return self.q_deg

    def error(self, label: str) -> ReachabilityError:
        """The refusal as an error whose message starts with ``label`` and the point."""
        return ReachabilityError(
            f"{label} {fmt_point(self.pose)} {self.message}",
            point=f"{label} {fmt_point(self.pose)}",
            joint=self.joint,
            value_deg=self.value_deg,
            range_deg=self.range_deg,
        )


def pose_reach(
    pose: np.ndarray,
    cfg: WorkspaceConfig,
    arm: ArmModel = MECA500,
    seed_deg: np.ndarray | None = None,
    floor: Floor | None = None,
    check_singularity: bool = True,
) -> PoseReach:
    """Checks one TCP pose.

    Args:
        pose: ``[x, y, z, alpha, beta, gamma]``, mm and deg.
        cfg: margins, singularity threshold.
        arm: the arm model (its ranges are the Meca500's own).
        seed_deg: (6,) IK seed, deg (default ``cfg.seed_joints_deg``).
        floor: lowest TCP z allowed (None: not checked).
        check_singularity: also apply the condition-number threshold.

    Returns:
        The verdict, with the IK solution when there is one.
    """
    p = np.asarray(pose, dtype=float)
    seed = np.asarray(cfg.seed_joints_deg if seed_deg is None else seed_deg, dtype=float)
    if floor is not None and p[2] < floor.z_mm:
        return PoseReach(p, False, "floor", f"is below the floor z = {floor.z_mm:g} mm ({floor.why})")
    lim = arm.joint_limits_deg
    try:
        q = inverse_kinematics(p, seed, arm)
    except UnreachableError:
        return PoseReach(p, False, "out_of_reach", "is out of the arm's reach (the wrist centre is beyond the arm)")
    except JointLimitError as exc:
        if exc.joint is None or exc.range_deg is None:
            return PoseReach(p, False, "joint_range", "is reachable only outside the joint ranges")
        j = exc.joint - 1
        q = np.asarray(exc.q_deg, dtype=float)
        return PoseReach(
            p,
            False,
            "joint_range",
            f"needs J{exc.joint} = {exc.value_deg:.1f} deg, outside its range {_fmt_range(*exc.range_deg)} "
            f"(margin {cfg.joint_margin_deg:g} deg)",
            q,
            exc.joint,
            exc.value_deg,
            exc.range_deg,
            float(joint_margins_deg(q, arm)[j]),
        )
    margins = joint_margins_deg(q, arm)
    j = int(np.argmin(margins))
    rng_j = (float(lim[j, 0]), float(lim[j, 1]))
    jac = unit_consistent_jacobian(geometric_jacobian(q, arm), cfg.singularity.length_scale_mm)
    kappa = condition_number(jac)
    if margins[j] < cfg.joint_margin_deg:
        return PoseReach(
            p,
            False,
            "joint_margin",
            f"needs J{j + 1} = {q[j]:.1f} deg, within {cfg.joint_margin_deg:g} deg of its range "
            f"{_fmt_range(*rng_j)} (workspace.joint_margin_deg)",
            q,
            j + 1,
            float(q[j]),
            rng_j,
            float(margins[j]),
            kappa,
        )
    if check_singularity and not kappa <= cfg.singularity.max_condition_number:
        wrist = f" (J5 = {q[4]:.1f} deg; the wrist is singular at J5 = 0)" if abs(q[4]) < _WRIST_NOTE_DEG else ""
        return PoseReach(
            p,
            False,
            "singular",
            f"is too near a singularity: condition number {kappa:.0f} of the unit-consistent Jacobian > "
            f"workspace.singularity.max_condition_number={cfg.singularity.max_condition_number:g}{wrist}",
            q,
            5 if wrist else None,
            float(q[4]) if wrist else None,
            (float(lim[4, 0]), float(lim[4, 1])) if wrist else None,
            float(margins[j]),
            kappa,
        )
    return PoseReach(p, True, "ok", "", q, j + 1, float(q[j]), rng_j, float(margins[j]), kappa)
