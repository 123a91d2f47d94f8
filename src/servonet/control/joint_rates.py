"""A base-frame TCP twist to joint rates: DLS (or the plain inverse) on the unit-consistent Jacobian."""

from __future__ import annotations

import numpy as np

from servonet.control.config import ControlConfig
from servonet.errors import KinematicsError
from servonet.kinematics import (
    MECA500,
    ArmModel,
    damped_least_squares_solve,
    geometric_jacobian,
    plain_inverse_solve,
    unit_consistent_jacobian,
)

__all__ = ["twist_to_joint_rates"]


def twist_to_joint_rates(
    q_deg: np.ndarray, twist: np.ndarray, cfg: ControlConfig, arm: ArmModel = MECA500
) -> tuple[np.ndarray, np.ndarray]:
    """Inverts the unit-consistent Jacobian for a base-frame twist.

    Args:
        q_deg: (6,) joint positions, deg.
        twist: (6,) ``[mm/s, deg/s]`` base-frame TCP twist.
        cfg: ``dls``, ``damping`` (dimensionless on the scaled J), ``length_scale_mm``.
        arm: the arm model.

    Returns:
        ``(qdot_deg_s (6,), jac_uc (6, 6))``; inf rates when the plain inverse
        meets an exactly singular Jacobian.
    """
    jac_uc = unit_consistent_jacobian(geometric_jacobian(q_deg, arm), cfg.length_scale_mm)
    twist_uc = np.concatenate([np.asarray(twist[:3], float) / cfg.length_scale_mm, np.deg2rad(twist[3:])])
    if cfg.dls:
        qdot_rad_s = damped_least_squares_solve(jac_uc, twist_uc, cfg.damping)
    else:
        try:
            qdot_rad_s = plain_inverse_solve(jac_uc, twist_uc)
        except KinematicsError:
            qdot_rad_s = np.full(6, np.inf)
    return np.rad2deg(qdot_rad_s), jac_uc
