"""The summary of an episode's step table: how it ended and how it went.

Stopping at z_a is ``reached`` only under the success rule (the TCP-die xy
error within ``ControlConfig.success_threshold_mm``, and with
``success_yaw_threshold_deg`` set the final yaw error within it too); the summary also holds
the final error and pose, the final yaw error, durations, speed ratios, conditioning, path
length and the safety events per rule.

The final yaw error (issue 12) is how far the fingers are from parallel to the die's faces:
the TCP's yaw about base z from :data:`FINGERS_REFERENCE_DEG` (the working orientation, whose
fingers are parallel to a die at yaw 0) minus the die's yaw as it lies, folded into [-45, 45)
(the die repeats every 90°), absolute, deg.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from servonet.control.safety import SafetyStatus
from servonet.control.step import BRANCH_ADMITTANCE, BRANCH_RISE
from servonet.kinematics import euler_xyz_to_matrix, fold_yaw_deg, yaw_deg

__all__ = ["ARRIVED", "FINGERS_REFERENCE_DEG", "STOP_REASONS", "arrival_outcome", "final_yaw_error_deg", "summarize"]

FINGERS_REFERENCE_DEG = (0.0, 90.0, 0.0)
"""The working orientation ``[α, β, γ]`` (deg) of every grid scan and scenario: at it the fingers
are parallel to the faces of a die at yaw 0."""
_DIE_SYMMETRY_DEG = 90.0

STOP_REASONS = (
    "reached",
    "arrived_off_target",
    "arrived_unverified",
    "safety",
    "command_failed",
    "max_steps",
    "time_limit",
    "interrupted",
    "error",
)
"""Why an episode ended (``summary["stop_reason"]``). Stopping at z_a is ``reached`` only
under the success rule (TCP-die xy error <= ``ControlConfig.success_threshold_mm``);
farther from the die (or over no die) it is ``arrived_off_target``; without a world to
measure the die (hardware) it is ``arrived_unverified``: the error is unknown. Ctrl-C ends
a run as ``interrupted``, any exception as ``error`` (``summary["error"]`` names it)."""

ARRIVED = "arrived"
"""The stop reason :func:`run_episode` hands :func:`summarize` when the loop stopped at z_a."""


def arrival_outcome(
    error_mm: float | None,
    measured: bool,
    success_threshold_mm: float,
    yaw_error_deg: float | None = None,
    success_yaw_threshold_deg: float | None = None,
) -> str:
    """The stop reason of an episode that stopped at z_a (the success rule).

    Args:
        error_mm: final TCP-die xy distance, mm (None: no die in the world).
        measured: whether a world measures the die (False on hardware).
        success_threshold_mm: the success radius, mm.
        yaw_error_deg: final yaw error, deg (None: the die's yaw is unknown).
        success_yaw_threshold_deg: the yaw part of the rule, deg; None: position only.
    """
    if not measured:
        return "arrived_unverified"
    if error_mm is None or not error_mm <= success_threshold_mm:
        return "arrived_off_target"
    if success_yaw_threshold_deg is not None and (
        yaw_error_deg is None or not yaw_error_deg <= success_yaw_threshold_deg
    ):
        return "arrived_off_target"
    return "reached"


def final_yaw_error_deg(tcp_euler_deg: np.ndarray, die_yaw_deg: float) -> float:
    """|fingers' yaw - die yaw| folded into [0, 45] deg (module docstring); NaN for a non-finite pose.

    Args:
        tcp_euler_deg: (3,) the TCP's ``[α, β, γ]``, deg.
        die_yaw_deg: the die's yaw as it lies, deg.
    """
    e = np.asarray(tcp_euler_deg, dtype=float)
    if not np.all(np.isfinite(e)):
        return float("nan")
    tool = yaw_deg(euler_xyz_to_matrix(e), euler_xyz_to_matrix(FINGERS_REFERENCE_DEG))
    return float(abs(fold_yaw_deg(tool - die_yaw_deg, _DIE_SYMMETRY_DEG)))


def summarize(
    steps: pd.DataFrame,
    stop_reason: str,
    target_xy: np.ndarray | None,
    t0_s: float,
    *,
    success_threshold_mm: float,
    measured: bool = True,
    target_yaw_deg: float | None = None,
    success_yaw_threshold_deg: float | None = None,
) -> dict:
    """Summary of a per-step table.

    Args:
        steps: the per-step table of :func:`run_episode`.
        stop_reason: one of :data:`STOP_REASONS`, or :data:`ARRIVED` (the loop
            stopped at z_a), which the success rule turns into ``reached``,
            ``arrived_off_target`` or ``arrived_unverified``.
        target_xy: die centre (x, y) mm at the end (sim), or None.
        t0_s: rig time of the first tick, s.
        success_threshold_mm: the success radius (``ControlConfig.success_threshold_mm``), mm.
        measured: whether a world measures the die (False on hardware: the error is unknown).
        target_yaw_deg: the die's yaw as it lies at the end (sim), deg, or None.
        success_yaw_threshold_deg: the success rule's yaw bound
            (``ControlConfig.success_yaw_threshold_deg``), deg; None: position only.

    Returns:
        JSON-able dict: ``reached`` (True only under the success rule, None when
        unverified), ``stop_reason``, ``final_error_mm`` (TCP-die
        xy, None without a world), ``final_yaw_error_deg`` (None without the die's yaw),
        ``success_threshold_mm``, ``success_yaw_threshold_deg``, ``final_tcp_pose``, ``steps``,
        ``duration_s``, ``time_to_target_s`` (None unless reached),
        ``max_joint_speed_ratio`` (commanded |qdot|/limit), ``max_raw_joint_speed_ratio``
        (before safety), ``min_manipulability``, ``max_kappa``, ``path_length_mm``,
        ``safety_events`` (ticks per rule), ``admittance_steps``, ``network_steps``.
    """
    if steps.empty:
        return {"reached": False, "stop_reason": stop_reason, "steps": 0}
    xyz = steps[["tcp_x_mm", "tcp_y_mm", "tcp_z_mm"]].to_numpy()
    error_mm = None if target_xy is None else float(np.linalg.norm(xyz[-1, :2] - target_xy))
    last = steps.iloc[-1]
    final_pose = [
        float(last[c]) for c in ("tcp_x_mm", "tcp_y_mm", "tcp_z_mm", "tcp_alpha_deg", "tcp_beta_deg", "tcp_gamma_deg")
    ]
    yaw_error = None
    if target_xy is not None and target_yaw_deg is not None:
        yaw_error = final_yaw_error_deg(np.array(final_pose[3:]), target_yaw_deg)
    if stop_reason == ARRIVED:
        stop_reason = arrival_outcome(error_mm, measured, success_threshold_mm, yaw_error, success_yaw_threshold_deg)
    reached = None if stop_reason == "arrived_unverified" else stop_reason == "reached"
    duration = float(last["t_s"] - t0_s)
    events = {}
    for flag in SafetyStatus:
        if flag:
            n = int(((steps["safety_status"].to_numpy() & int(flag)) != 0).sum())
            if n:
                events[flag.name] = n
    finite_raw = steps["speed_ratio_raw"].replace([np.inf], np.nan)
    return {
        "reached": reached,
        "stop_reason": stop_reason,
        "final_error_mm": error_mm,
        "final_yaw_error_deg": yaw_error,
        "success_threshold_mm": float(success_threshold_mm),
        "success_yaw_threshold_deg": success_yaw_threshold_deg,
        "target_xy_mm": None if target_xy is None else [float(v) for v in target_xy],
        "final_tcp_pose": final_pose,
        "steps": len(steps),
        "duration_s": duration,
        "time_to_target_s": duration if reached else None,
        "max_joint_speed_ratio": float(steps["speed_ratio_cmd"].max()),
        "max_raw_joint_speed_ratio": float(finite_raw.max()) if finite_raw.notna().any() else None,
        "raw_nonfinite_steps": int(np.isinf(steps["speed_ratio_raw"]).sum()),
        "min_manipulability": float(steps["manipulability"].min()),
        "max_kappa": float(steps["kappa"].replace([np.inf], np.nan).max()),
        "path_length_mm": float(np.linalg.norm(np.diff(xyz, axis=0), axis=1).sum()),
        "safety_events": events,
        "admittance_steps": int((steps["branch"] == BRANCH_ADMITTANCE).sum()),
        "rise_steps": int((steps["branch"] == BRANCH_RISE).sum()),
        "network_steps": {k: int(v) for k, v in steps["network"].value_counts().items() if k != "none"},
    }
