"""Meca500 kinematics: arm model, DH forward kinematics, geometric Jacobian, DLS, rotations, IK.

Units. At this package's boundary everything is in Meca500 units: joint angles
in deg, lengths in mm, poses ``[x, y, z, alpha, beta, gamma]`` in mm and deg
with Mecademic's mobile XYZ Euler convention ``R = Rx(alpha) Ry(beta) Rz(gamma)``.
Inside, angles are converted to rad in exactly one place
(:func:`~servonet.kinematics.arm.theta_rad`) and lengths stay in mm.

Modules: :mod:`~servonet.kinematics.arm` (DH table, ranges, speeds),
:mod:`~servonet.kinematics.fk` (FK, Jacobian, TCP velocity),
:mod:`~servonet.kinematics.dls` (damped least squares, conditioning),
:mod:`~servonet.kinematics.rotations` (Euler angles, poses),
:mod:`~servonet.kinematics.ik` (closed-form IK).
"""

from servonet.kinematics.arm import MECA500, MECA500_FLANGE, ArmModel, within_joint_limits
from servonet.kinematics.dls import (
    condition_number,
    damped_least_squares,
    damped_least_squares_solve,
    manipulability,
    plain_inverse_solve,
    unit_consistent_jacobian,
)
from servonet.kinematics.fk import dh_transform, forward_kinematics, geometric_jacobian, link_frames, tcp_velocity
from servonet.kinematics.ik import inverse_kinematics, wrap_to_seed
from servonet.kinematics.rotations import (
    euler_xyz_to_matrix,
    fold_yaw_deg,
    matrix_to_euler_xyz,
    matrix_to_pose,
    pose_to_matrix,
    rotation_from_vector_deg,
    rotation_vector_deg,
    slerp_rotation,
    yaw_deg,
    yawed_pose,
)

__all__ = [
    "MECA500",
    "MECA500_FLANGE",
    "ArmModel",
    "condition_number",
    "damped_least_squares",
    "damped_least_squares_solve",
    "dh_transform",
    "euler_xyz_to_matrix",
    "fold_yaw_deg",
    "forward_kinematics",
    "geometric_jacobian",
    "inverse_kinematics",
    "link_frames",
    "manipulability",
    "matrix_to_euler_xyz",
    "matrix_to_pose",
    "plain_inverse_solve",
    "pose_to_matrix",
    "rotation_from_vector_deg",
    "rotation_vector_deg",
    "slerp_rotation",
    "tcp_velocity",
    "unit_consistent_jacobian",
    "within_joint_limits",
    "wrap_to_seed",
    "yaw_deg",
    "yawed_pose",
]
