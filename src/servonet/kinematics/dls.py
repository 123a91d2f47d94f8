"""Damped least squares and conditioning, on the unit-consistent Jacobian.

Mixed units make raw singular values meaningless, so conditioning measures
(:func:`manipulability`, :func:`condition_number`) and the damped inverse used
by the controller act on :func:`unit_consistent_jacobian`, whose linear rows are
divided by a characteristic length (mm), making every entry rad-like.
"""

from __future__ import annotations

import numpy as np

from servonet.errors import KinematicsError

__all__ = [
    "condition_number",
    "damped_least_squares",
    "damped_least_squares_solve",
    "manipulability",
    "plain_inverse_solve",
    "unit_consistent_jacobian",
]


def unit_consistent_jacobian(jac: np.ndarray, length_scale_mm: float) -> np.ndarray:
    """Divides the linear rows of a geometric Jacobian by a characteristic length.

    Args:
        jac: (6, 6) geometric Jacobian, linear rows in mm/rad.
        length_scale_mm: characteristic length L, mm (e.g. 100).

    Returns:
        (6, 6) Jacobian whose linear rows are in L-units per rad, so that
        singular values, manipulability and the condition number compare
        like with like.
    """
    if length_scale_mm <= 0:
        raise KinematicsError(f"length_scale_mm must be > 0, got {length_scale_mm}")
    scaled = np.array(jac, dtype=float, copy=True)
    scaled[:3] /= length_scale_mm
    return scaled


def damped_least_squares(jac: np.ndarray, damping: float) -> np.ndarray:
    """Damped least-squares inverse ``J^T (J J^T + lambda^2 I)^-1`` (eq. 2.21).

    Args:
        jac: (m, n) Jacobian.
        damping: lambda, in the units of the Jacobian's singular values.

    Returns:
        (n, m) damped inverse.
    """
    jac = np.asarray(jac, dtype=float)
    m = jac.shape[0]
    return jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(m), np.eye(m))


def damped_least_squares_solve(jac: np.ndarray, twist: np.ndarray, damping: float) -> np.ndarray:
    """Joint rates ``J^T (J J^T + lambda^2 I)^-1 v`` for a task twist.

    Args:
        jac: (m, n) Jacobian.
        twist: (m,) task velocity in the Jacobian's row units.
        damping: lambda, in the units of the Jacobian's singular values.

    Returns:
        (n,) joint rates in the Jacobian's column units (rad/s).
    """
    jac = np.asarray(jac, dtype=float)
    m = jac.shape[0]
    return jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(m), np.asarray(twist, float))


def plain_inverse_solve(jac: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """Joint rates ``J^-1 v`` (eq. 2.14), unbounded near singularities.

    Raises:
        KinematicsError: when J is exactly singular.
    """
    try:
        return np.linalg.solve(np.asarray(jac, float), np.asarray(twist, float))
    except np.linalg.LinAlgError as exc:
        raise KinematicsError("Jacobian is exactly singular; use damped least squares") from exc


def manipulability(jac: np.ndarray) -> float:
    """Yoshikawa manipulability ``sqrt(det(J J^T))`` (use a unit-consistent J)."""
    return float(np.prod(np.linalg.svd(np.asarray(jac, float), compute_uv=False)))


def condition_number(jac: np.ndarray) -> float:
    """Ratio of largest to smallest singular value (inf when singular)."""
    sv = np.linalg.svd(np.asarray(jac, float), compute_uv=False)
    return float(np.inf) if sv[-1] <= 0 else float(sv[0] / sv[-1])
