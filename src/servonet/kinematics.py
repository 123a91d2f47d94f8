"""Meca500 kinematics: DH forward kinematics, geometric Jacobian, IK, DLS.

Units. At this module's boundary everything is in Meca500 units: joint angles
in deg, lengths in mm, poses ``[x, y, z, alpha, beta, gamma]`` in mm and deg
with Mecademic's mobile XYZ Euler convention ``R = Rx(alpha) Ry(beta) Rz(gamma)``.
Inside, angles are converted to rad in exactly one place (:func:`_theta_rad`)
and lengths stay in mm. The geometric Jacobian maps joint rates in rad/s to
``[linear mm/s; angular rad/s]`` in the base frame (thesis eq. 4.9).

Mixed units make raw singular values meaningless, so conditioning measures
(:func:`manipulability`, :func:`condition_number`) and the damped inverse used
by the controller act on :func:`unit_consistent_jacobian`, whose linear rows are
divided by a characteristic length (mm), making every entry rad-like.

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
(``servonet.workspace``); nothing widens a range to fit a target.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from servonet.errors import JointLimitError, KinematicsError, UnreachableError

__all__ = [
    "ArmModel",
    "MECA500",
    "MECA500_FLANGE",
    "dh_transform",
    "link_frames",
    "forward_kinematics",
    "geometric_jacobian",
    "tcp_velocity",
    "unit_consistent_jacobian",
    "damped_least_squares",
    "damped_least_squares_solve",
    "plain_inverse_solve",
    "manipulability",
    "condition_number",
    "euler_xyz_to_matrix",
    "matrix_to_euler_xyz",
    "pose_to_matrix",
    "matrix_to_pose",
    "inverse_kinematics",
    "within_joint_limits",
    "wrap_to_seed",
]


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


def _theta_rad(q_deg: np.ndarray, arm: ArmModel) -> np.ndarray:
    """The one deg -> rad conversion of joint angles (adds the DH offsets)."""
    q = np.asarray(q_deg, dtype=float)
    if q.shape != (6,):
        raise KinematicsError(f"joint vector must have shape (6,), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise KinematicsError(f"joint vector is not finite: {q.tolist()}")
    return np.deg2rad(q + arm.dh[:, 3])


def dh_transform(a_mm, alpha_rad, d_mm, theta_rad) -> np.ndarray:
    """Homogeneous transform of one DH link (thesis eq. 2.10), or of many at once.

    Args:
        a_mm, alpha_rad, d_mm, theta_rad: link parameters (mm, rad); scalars or
            arrays broadcasting to one shape ``S``.

    Returns:
        (*S, 4, 4) transform(s) from frame i to frame i-1, translation in mm.
    """
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    t = np.zeros(np.broadcast(a_mm, alpha_rad, d_mm, theta_rad).shape + (4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 2], t[..., 0, 3] = ct, -st * ca, st * sa, a_mm * ct
    t[..., 1, 0], t[..., 1, 1], t[..., 1, 2], t[..., 1, 3] = st, ct * ca, -ct * sa, a_mm * st
    t[..., 2, 1], t[..., 2, 2], t[..., 2, 3] = sa, ca, d_mm
    t[..., 3, 3] = 1.0
    return t


def link_frames(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """Cumulative frames ``T_0^0 ... T_6^0`` of the chain.

    Args:
        q_deg: (6,) joint angles, deg.
        arm: the arm model.

    Returns:
        (7, 4, 4) transforms of frames 0..6 in the base frame, mm.
    """
    return _chain_frames(_theta_rad(q_deg, arm), arm)


def _chain_frames(theta_rad: np.ndarray, arm: ArmModel) -> np.ndarray:
    """Cumulative frames of the first links of the chain, for one or many joint vectors.

    Args:
        theta_rad: (..., n) DH joint angles (offsets included) of links 1..n, rad.
        arm: the arm model.

    Returns:
        (..., n + 1, 4, 4) frames ``T_0^0 ... T_n^0`` in the base frame, mm.
    """
    n = theta_rad.shape[-1]
    dh = arm.dh[:n]
    links = dh_transform(dh[:, 0], np.deg2rad(dh[:, 1]), dh[:, 2], theta_rad)
    frames = np.empty(links.shape[:-3] + (n + 1, 4, 4))
    frames[..., 0, :, :] = np.eye(4)
    for i in range(n):
        frames[..., i + 1, :, :] = frames[..., i, :, :] @ links[..., i, :, :]
    return frames


def forward_kinematics(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """TCP pose in the base frame.

    Args:
        q_deg: (6,) joint angles, deg.
        arm: the arm model (default: with the gripper tool row).

    Returns:
        (4, 4) homogeneous transform, translation in mm.
    """
    return link_frames(q_deg, arm)[6]


def geometric_jacobian(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """Geometric Jacobian of the TCP in the base frame (thesis eq. 4.9).

    Args:
        q_deg: (6,) joint angles, deg.
        arm: the arm model.

    Returns:
        (6, 6) matrix mapping joint rates in rad/s to the twist
        ``[v_x, v_y, v_z (mm/s), w_x, w_y, w_z (rad/s)]``.
    """
    frames = link_frames(q_deg, arm)
    p_e = frames[6][:3, 3]
    jac = np.empty((6, 6))
    for i in range(6):
        z = frames[i][:3, 2]
        jac[:3, i] = np.cross(z, p_e - frames[i][:3, 3])
        jac[3:, i] = z
    return jac


def tcp_velocity(q_deg: np.ndarray, qdot_deg_s: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """TCP velocity as the Meca500's GetRtCartVel reports it.

    Args:
        q_deg: (6,) joint angles, deg.
        qdot_deg_s: (6,) joint rates, deg/s.

    Returns:
        (6,) ``[v_x, v_y, v_z (mm/s), w_x, w_y, w_z (deg/s)]`` in the base frame.
    """
    twist = geometric_jacobian(q_deg, arm) @ np.deg2rad(np.asarray(qdot_deg_s, dtype=float))
    twist[3:] = np.rad2deg(twist[3:])
    return twist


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


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_xyz_to_matrix(euler_deg: np.ndarray) -> np.ndarray:
    """Mecademic mobile XYZ Euler angles to a rotation matrix.

    Args:
        euler_deg: (3,) ``[alpha, beta, gamma]``, deg.

    Returns:
        (3, 3) ``Rx(alpha) @ Ry(beta) @ Rz(gamma)``.
    """
    a, b, g = np.deg2rad(np.asarray(euler_deg, dtype=float))
    return _rot_x(a) @ _rot_y(b) @ _rot_z(g)


_GIMBAL_EPS = 1e-9


def matrix_to_euler_xyz(rot: np.ndarray) -> np.ndarray:
    """Rotation matrix to Mecademic mobile XYZ Euler angles.

    beta lies in [-90, 90] deg. At gimbal lock (beta = +-90 deg, the working
    orientation [0, 90, 0] of this project) only alpha +- gamma is defined;
    alpha is then reported as 0 and gamma carries the whole rotation.

    Returns:
        (3,) ``[alpha, beta, gamma]``, deg, alpha and gamma in (-180, 180].
    """
    r = np.asarray(rot, dtype=float)
    sb = float(np.clip(r[0, 2], -1.0, 1.0))
    cb = float(np.hypot(r[0, 0], r[0, 1]))
    beta = np.arctan2(sb, cb)
    if cb > _GIMBAL_EPS:
        alpha = np.arctan2(-r[1, 2], r[2, 2])
        gamma = np.arctan2(-r[0, 1], r[0, 0])
    else:
        # R = Rx(a) Ry(+-90) Rz(g): the lower-left block depends on a +- g only.
        alpha = 0.0
        gamma = np.arctan2(r[1, 0], r[1, 1])
    return np.rad2deg(np.array([alpha, beta, gamma]))


def pose_to_matrix(pose: np.ndarray) -> np.ndarray:
    """``[x, y, z, alpha, beta, gamma]`` (mm, deg) to a (4, 4) transform (mm)."""
    p = np.asarray(pose, dtype=float)
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise KinematicsError(f"pose must be 6 finite numbers [x,y,z,a,b,g], got {pose!r}")
    t = np.eye(4)
    t[:3, :3] = euler_xyz_to_matrix(p[3:])
    t[:3, 3] = p[:3]
    return t


def matrix_to_pose(transform: np.ndarray) -> np.ndarray:
    """(4, 4) transform (mm) to ``[x, y, z, alpha, beta, gamma]`` (mm, deg)."""
    t = np.asarray(transform, dtype=float)
    return np.concatenate([t[:3, 3], matrix_to_euler_xyz(t[:3, :3])])


def within_joint_limits(q_deg: np.ndarray, arm: ArmModel = MECA500, tol_deg: float = 1e-6) -> bool:
    """Whether every joint lies inside its range (with a tolerance, deg)."""
    q = np.asarray(q_deg, dtype=float)
    lo, hi = arm.joint_limits_deg[:, 0], arm.joint_limits_deg[:, 1]
    return bool(np.all(q >= lo - tol_deg) and np.all(q <= hi + tol_deg))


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
        JointLimitError: it is reachable only outside the joint ranges.
    """
    target = pose_to_matrix(pose)
    seed = np.asarray(q_seed_deg, dtype=float)
    seed_theta = _theta_rad(seed, arm)
    offsets = arm.dh[:, 3]
    arm_branches = _arm_solutions(_wrist_centre(target, arm), arm)
    if not arm_branches:
        raise UnreachableError(f"pose {np.round(pose, 3).tolist()} is out of reach (wrist centre beyond the arm)")
    th123 = np.array(arm_branches)
    # Frame 3 from the joint angles in deg, converted as forward_kinematics does.
    q123 = np.rad2deg(th123) - offsets[:3]
    r03 = _chain_frames(np.deg2rad(q123 + offsets[:3]), arm)[:, 3, :3, :3]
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
    raise JointLimitError(
        f"pose {np.round(pose, 3).tolist()} is reachable only outside the joint ranges {arm.joint_limits_deg.tolist()}"
    )
