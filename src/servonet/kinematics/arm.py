"""The arm model: the Meca500's DH table, joint ranges and speeds.

The DH table is thesis Table 4.2 (a, alpha, d, theta offset), with the tool
translation absorbed in the last row (a6 = 55 mm, d6 = 125 mm). The flange-only
row is a6 = 0, d6 = 70 mm. Joint ranges and speeds are Table 3.1, the Meca500
R3 firmware's own (``SetJointLimits`` can only narrow them), with J6 the
multi-turn joint: +-36,000 deg (100 turns; the table's "+-36" lost its
thousands).

J5 is +-115 deg, as on the real arm. With the tool row above, arrival at
z = 17 mm at orientation [0, 90, 0] then needs |q5| > 115 deg for x < ~229 mm
on y = 0 (the TCP at [210, 0, 17] needs q5 = -124.8 deg), so the thesis's
working region around x = 230 is half out of reach: its DH or tool numbers
can't all be exact. Our working region sits inside the reachable set
(README, Working region); nothing widens a range to fit a target.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from servonet.errors import KinematicsError

__all__ = ["MECA500", "MECA500_FLANGE", "ArmModel", "theta_rad", "within_joint_limits"]


@dataclass(frozen=True)
class ArmModel:
    """Geometry and limits of a 6R arm in DH form.

    Attributes:
        dh: (6, 4) rows ``(a_mm, alpha_deg, d_mm, theta_offset_deg)``; the joint
            angle is ``theta = q + theta_offset``.
        joint_limits_deg: (6, 2) ``[min, max]`` joint ranges, deg.
        joint_speed_limits_deg_s: (6,) symmetric joint speed bounds, deg/s.
    """

    dh: np.ndarray = field(
        default_factory=lambda: np.array(
            [
                [0.0, -90.0, 135.0, 0.0],
                [135.0, 0.0, 0.0, -90.0],
                [38.0, -90.0, 0.0, 0.0],
                [0.0, 90.0, 120.0, 0.0],
                [0.0, -90.0, 0.0, 0.0],
                [55.0, 0.0, 125.0, -180.0],
            ]
        )
    )
    joint_limits_deg: np.ndarray = field(
        default_factory=lambda: np.array(
            [
                [-175.0, 175.0],
                [-70.0, 90.0],
                [-135.0, 70.0],
                [-170.0, 170.0],
                [-115.0, 115.0],
                [-36000.0, 36000.0],
            ]
        )
    )
    joint_speed_limits_deg_s: np.ndarray = field(
        default_factory=lambda: np.array([150.0, 150.0, 180.0, 300.0, 300.0, 500.0])
    )

    def with_tool(self, a6_mm: float, d6_mm: float) -> ArmModel:
        """Returns a copy whose last DH row carries the given tool offset (mm)."""
        dh = self.dh.copy()
        dh[5, 0] = a6_mm
        dh[5, 2] = d6_mm
        return replace(self, dh=dh)


MECA500 = ArmModel()
"""Meca500 R3 with the MEGP gripper tool row: TCP at the pinch centre."""

MECA500_FLANGE = MECA500.with_tool(a6_mm=0.0, d6_mm=70.0)
"""Meca500 R3 without tool: the last frame is the flange."""


def theta_rad(q_deg: np.ndarray, arm: ArmModel) -> np.ndarray:
    """The one deg -> rad conversion of joint angles (adds the DH offsets)."""
    q = np.asarray(q_deg, dtype=float)
    if q.shape != (6,):
        raise KinematicsError(f"joint vector must have shape (6,), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise KinematicsError(f"joint vector is not finite: {q.tolist()}")
    return np.deg2rad(q + arm.dh[:, 3])


def within_joint_limits(q_deg: np.ndarray, arm: ArmModel = MECA500, tol_deg: float = 1e-6) -> bool:
    """Whether every joint lies inside its range (with a tolerance, deg)."""
    q = np.asarray(q_deg, dtype=float)
    lo, hi = arm.joint_limits_deg[:, 0], arm.joint_limits_deg[:, 1]
    return bool(np.all(q >= lo - tol_deg) and np.all(q <= hi + tol_deg))
