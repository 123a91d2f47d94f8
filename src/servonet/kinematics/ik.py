"""Closed-form inverse kinematics of the Meca500, nearest the seed inside the joint ranges."""

from __future__ import annotations

import numpy as np

from servonet.errors import JointLimitError, UnreachableError
from servonet.kinematics.arm import MECA500, ArmModel, theta_rad
from servonet.kinematics.fk import chain_frames, dh_transform, forward_kinematics
from servonet.kinematics.rotations import pose_to_matrix

__all__ = ["inverse_kinematics", "wrap_to_seed"]


_WRAP_TOL_DEG = 1e-9  # range tolerance of wrapped joint angles, deg
_TURNS = np.array([-1.0, 0.0, 1.0])  # extra turns tried around the seed's turn


def wrap_to_seed(angle_deg: float, seed_deg: float, lo_deg: float, hi_deg: float) -> float | None:
    """The angle ``angle + k*360`` nearest the seed inside ``[lo, hi]``, or None (deg)."""
    wrapped = _wrap_joints_to_seed(
        np.array([angle_deg], dtype=float),
        np.array([seed_deg], dtype=float),
        np.array([[lo_deg, hi_deg]], dtype=float),
    )[0]
    return None if np.isnan(wrapped) else float(wrapped)


def _wrap_joints_to_seed(q_deg: np.ndarray, seed_deg: np.ndarray, limits_deg: np.ndarray) -> np.ndarray:
    """:func:`wrap_to_seed` of many joint vectors at once.

    Args:
        q_deg: (..., n) joint angles, deg.
        seed_deg: (n,) seed angles, deg.
        limits_deg: (n, 2) ``[min, max]`` ranges, deg.

    Returns:
        (..., n) wrapped angles, deg; NaN where no turn lies inside the range.
    """
    q = q_deg[..., None]
    seed = seed_deg[:, None]
    turns = q + 360.0 * (np.round((seed - q) / 360.0) + _TURNS)
    inside = (turns >= limits_deg[:, :1] - _WRAP_TOL_DEG) & (turns <= limits_deg[:, 1:] + _WRAP_TOL_DEG)
    # argmin keeps the first of equally near turns, like min() over them in order.
    dist = np.where(inside, np.abs(turns - seed), np.inf)
    wrapped = np.take_along_axis(turns, np.argmin(dist, axis=-1)[..., None], axis=-1)[..., 0]
    wrapped[~inside.any(axis=-1)] = np.nan
    return wrapped


def _wrist_centre(target: np.ndarray, arm: ArmModel) -> np.ndarray:
    """Wrist centre (origin of frames 4 and 5) for a TCP target, mm."""
    a6, d6 = arm.dh[5, 0], arm.dh[5, 2]
    return target[:3, 3] - d6 * target[:3, 2] - a6 * target[:3, 0]


def _arm_solutions(p_w: np.ndarray, arm: ArmModel) -> list[np.ndarray]:
    """Closed-form (theta1, theta2, theta3) in rad placing frame 4 at ``p_w``."""
    a2, a3, d1, d4 = arm.dh[1, 0], arm.dh[2, 0], arm.dh[0, 2], arm.dh[3, 2]
    link = np.hypot(a3, d4)
    phi = np.arctan2(d4, a3)
    solutions = []
    base_angle = np.arctan2(p_w[1], p_w[0])
    for theta1 in (base_angle, base_angle + np.pi):
        t1 = dh_transform(0.0, np.deg2rad(arm.dh[0, 1]), d1, theta1)
        local = t1[:3, :3].T @ (p_w - t1[:3, 3])
        px, py = local[0], local[1]
        cos_g = (px * px + py * py - a2 * a2 - link * link) / (2.0 * a2 * link)
        if abs(cos_g) > 1.0 + 1e-12:
            continue
        cos_g = float(np.clip(cos_g, -1.0, 1.0))
        for gamma in {np.arccos(cos_g), -np.arccos(cos_g)}:
            theta2 = np.arctan2(py, px) - np.arctan2(link * np.sin(gamma), a2 + link * np.cos(gamma))
            solutions.append(np.array([theta1, theta2, gamma - phi]))
    return solutions


def _wrist_solutions(r36: np.ndarray, seed_theta4: float) -> list[np.ndarray]:
    """(theta4, theta5, theta6) in rad with ``R36 = Rz(t4) Ry(-t5) Rz(t6)``."""
    sb = np.hypot(r36[0, 2], r36[1, 2])
    if sb < 1e-9:
        # Wrist singularity: only t4 - t5-sign * t6 is defined; keep the seed's t4.
        t4 = seed_theta4
        total = np.arctan2(r36[1, 0], r36[0, 0])  # t4 + t6 (cos b = +1) or t4 - t6
        t6 = total - t4 if r36[2, 2] > 0 else t4 - total
        t5 = 0.0 if r36[2, 2] > 0 else np.pi
        return [np.array([t4, t5, t6])]
    out = []
    for sign in (1.0, -1.0):
        b = np.arctan2(sign * sb, r36[2, 2])
        sbs = np.sin(b)
        t4 = np.arctan2(r36[1, 2] / sbs, r36[0, 2] / sbs)
        t6 = np.arctan2(r36[2, 1] / sbs, -r36[2, 0] / sbs)
        out.append(np.array([t4, -b, t6]))
    return out


_IK_ROT_TOL = 1e-8  # largest accepted Frobenius rotation residual of an IK solution


def inverse_kinematics(
    pose: np.ndarray,
    q_seed_deg: np.ndarray,
    arm: ArmModel = MECA500,
    tol_mm: float = 1e-6,
) -> np.ndarray:
    """Joint angles reaching a TCP pose, nearest the seed and inside the ranges.

    Closed form: the spherical wrist (joints 4-6 meet at one point) splits the
    problem into an elbow arm reaching the wrist centre and a ZYZ-like wrist;
    up to 8 branches are enumerated, multi-turn joints are wrapped to the seed,
    and the branch nearest the seed that respects every range is returned.
    Works at the wrist singularity (q5 = 0), e.g. from the home pose.

    Args:
        pose: ``[x, y, z, alpha, beta, gamma]`` (mm, deg, mobile XYZ Euler).
        q_seed_deg: (6,) joint angles to stay near, deg.
        arm: the arm model.
        tol_mm: largest accepted FK residual of a solution, mm.

    Returns:
        (6,) joint angles, deg.

    Raises:
        UnreachableError: the pose is outside the arm's reach.
        JointLimitError: it is reachable only outside the joint ranges; names the
            joint (``.joint``, 1-based), its value and its range in the closest solution.
    """
    target = pose_to_matrix(pose)
    seed = np.asarray(q_seed_deg, dtype=float)
    seed_theta = theta_rad(seed, arm)
    offsets = arm.dh[:, 3]
    arm_branches = _arm_solutions(_wrist_centre(target, arm), arm)
    if not arm_branches:
        raise UnreachableError(f"pose {np.round(pose, 3).tolist()} is out of reach (wrist centre beyond the arm)")
    th123 = np.array(arm_branches)
    # Frame 3 from the joint angles in deg, converted as forward_kinematics does.
    q123 = np.rad2deg(th123) - offsets[:3]
    r03 = chain_frames(np.deg2rad(q123 + offsets[:3]), arm)[:, 3, :3, :3]
    r36 = np.swapaxes(r03, 1, 2) @ target[:3, :3]
    raw = [  # joint angles of every branch before wrapping, deg
        np.rad2deg(np.concatenate([th123[k], th456])) - offsets
        for k in range(len(th123))
        for th456 in _wrist_solutions(r36[k], seed_theta[3])
    ]
    candidates = _wrap_joints_to_seed(np.array(raw), seed, arm.joint_limits_deg)
    candidates = candidates[~np.isnan(candidates).any(axis=1)]
    # Nearest the seed first (stable: equally near branches keep their order), so the
    # first that reaches the target is the nearest valid one.
    order = np.argsort(np.sum((candidates - seed) ** 2, axis=1), kind="stable")
    for q in candidates[order]:
        reached = forward_kinematics(q, arm)
        pos_err_mm = np.linalg.norm(reached[:3, 3] - target[:3, 3])
        rot_err = np.linalg.norm(reached[:3, :3] - target[:3, :3])
        if pos_err_mm <= tol_mm and rot_err <= _IK_ROT_TOL:
            return q
    raise _joint_limit_error(pose, np.array(raw), seed, arm, target, tol_mm)


def _joint_limit_error(
    pose: np.ndarray, raw_deg: np.ndarray, seed_deg: np.ndarray, arm: ArmModel, target: np.ndarray, tol_mm: float
) -> JointLimitError:
    """The error for a pose every solution of which breaks a range, naming the closest solution's worst joint.

    Each branch's joints are turned (k * 360 deg) to their smallest range violation
    (nearest the seed among equals); the branch whose largest violation is smallest
    is the closest one (nearest the seed among equals).
    """
    lo, hi = arm.joint_limits_deg[:, 0], arm.joint_limits_deg[:, 1]
    turns = raw_deg[..., None] + 360.0 * (np.round((seed_deg[:, None] - raw_deg[..., None]) / 360.0) + _TURNS)
    violation = np.maximum(np.maximum(lo[:, None] - turns, turns - hi[:, None]), 0.0)
    dist = np.where(violation == violation.min(axis=-1, keepdims=True), np.abs(turns - seed_deg[:, None]), np.inf)
    pick = np.argmin(dist, axis=-1)[..., None]
    q_all = np.take_along_axis(turns, pick, axis=-1)[..., 0]
    v_all = np.take_along_axis(violation, pick, axis=-1)[..., 0]
    reached = [forward_kinematics(q, arm) for q in q_all]
    reaches = [
        np.linalg.norm(t[:3, 3] - target[:3, 3]) <= tol_mm and np.linalg.norm(t[:3, :3] - target[:3, :3]) <= _IK_ROT_TOL
        for t in reached
    ]
    shown = np.round(np.asarray(pose, dtype=float), 3).tolist()
    if not any(reaches):
        return JointLimitError(
            f"pose {shown} is reachable only outside the joint ranges {arm.joint_limits_deg.tolist()}"
        )
    worst = np.where(reaches, v_all.max(axis=1), np.inf)
    near = np.where(worst == worst.min(), np.sum((q_all - seed_deg) ** 2, axis=1), np.inf)
    q = q_all[int(np.argmin(near))]
    j = int(np.argmax(np.maximum(np.maximum(lo - q, q - hi), 0.0)))
    rng = (float(lo[j]), float(hi[j]))
    return JointLimitError(
        f"pose {shown} is reachable only outside the joint ranges: its closest solution needs "
        f"J{j + 1} = {q[j]:.1f} deg, outside its range [{rng[0]:g}, {rng[1]:g}] deg",
        joint=j + 1,
        value_deg=float(q[j]),
        range_deg=rng,
        q_deg=[float(v) for v in q],
    )
