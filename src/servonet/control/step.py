"""The per-step record: what one tick decided, as one flat row with units in the column names.

:class:`StepDecision` is what the tick hands over; :func:`step_record` adds the
measured state (joints, TCP pose, wrench), the Jacobian's conditioning and the
safety verdict and returns the row ``run_episode`` appends to the step table.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from servonet.control.safety import SafetyVerdict, all_finite
from servonet.kinematics import ArmModel, condition_number, manipulability, matrix_to_pose

__all__ = [
    "BRANCH_ADMITTANCE",
    "BRANCH_ARRIVED",
    "BRANCH_CNN",
    "BRANCH_NONE",
    "BRANCH_RISE",
    "BRANCH_STOP",
    "StepDecision",
    "step_record",
]

BRANCH_CNN = "cnn"
BRANCH_ADMITTANCE = "admittance"
BRANCH_ARRIVED = "arrived"
BRANCH_NONE = "none"
BRANCH_RISE = "rise"  # straight up after a push ended in the refine range (switching.rise_after_push_to_mm)
BRANCH_STOP = "stop"
"""The row :meth:`~servonet.control.loop.ServoController.stop_record` adds: the zero command that ended a run."""

_J = tuple(f"{i}" for i in range(1, 7))
_POSE = ("x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg")
_TWIST = ("vx_mm_s", "vy_mm_s", "vz_mm_s", "wx_deg_s", "wy_deg_s", "wz_deg_s")
_WRENCH = ("fx_n", "fy_n", "fz_n", "tx_nm", "ty_nm", "tz_nm")


def _zeros() -> np.ndarray:
    return np.zeros(6)


@dataclass(frozen=True)
class StepDecision:
    """What one tick decided (the defaults: no motion, no network ran).

    Attributes:
        branch: ``cnn`` | ``admittance`` | ``arrived`` | ``none`` (non-finite inputs) | ``stop``
            (the zero command that ended a run between ticks).
        network: the network role that ran (``coarse`` | ``refine``), or ``none``.
        v_pred: (6,) the network's raw output (NaN when none ran).
        twist: (6,) commanded TCP twist before DLS, ``[mm/s, deg/s]``.
        qdot_raw_deg_s: (6,) joint rates before safety and EMA, deg/s.
        qdot_cmd_deg_s: (6,) the command sent, deg/s.
        frame_age_s: age of the frame the network saw, s (None: no frame used).
        image_offset_mm: (2,) the die's xy offset from the image that drove the law
            (:mod:`servonet.control.image_xy`), mm; None: the network's drove.
    """

    branch: str
    network: str = "none"
    v_pred: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    twist: np.ndarray = field(default_factory=_zeros)
    qdot_raw_deg_s: np.ndarray = field(default_factory=_zeros)
    qdot_cmd_deg_s: np.ndarray = field(default_factory=_zeros)
    frame_age_s: float | None = None
    image_offset_mm: np.ndarray | None = None


def _vec(prefix: str, values: np.ndarray, names: tuple[str, ...]) -> dict:
    return {f"{prefix}{n}": float(v) for n, v in zip(names, values, strict=True)}


def step_record(
    decision: StepDecision,
    verdict: SafetyVerdict,
    q_deg: np.ndarray,
    tcp: np.ndarray | None,
    jac_uc: np.ndarray | None,
    wrench: np.ndarray,
    arm: ArmModel,
) -> dict:
    """One row of the step table.

    Args:
        decision: what the tick decided.
        verdict: the safety supervisor's verdict (scales, condition, status bits).
        q_deg: (6,) measured joints, deg.
        tcp: (4, 4) TCP pose from ``q_deg`` (mm), None when the joints were not finite.
        jac_uc: (6, 6) unit-consistent Jacobian at ``q_deg`` (None when ``tcp`` is None).
        wrench: (6,) base-frame wrench ``[N, N*m]`` (NaN without a sensor).
        arm: the arm model (joint speed limits of the speed ratios).
    """
    pose = matrix_to_pose(tcp) if tcp is not None else np.full(6, np.nan)
    manip, kappa = (manipulability(jac_uc), condition_number(jac_uc)) if jac_uc is not None else (np.nan, np.nan)
    limits = arm.joint_speed_limits_deg_s
    qdot_raw, qdot_cmd = decision.qdot_raw_deg_s, decision.qdot_cmd_deg_s
    rec: dict = {"branch": decision.branch, "network": decision.network}
    rec.update(_vec("q", q_deg, _J))
    rec.update(_vec("qdot_raw", qdot_raw, _J))
    rec.update(_vec("qdot_cmd", qdot_cmd, _J))
    rec.update(_vec("tcp_", pose, _POSE))
    rec.update(_vec("pred_v", decision.v_pred, _J))
    rec.update(_vec("twist_", decision.twist, _TWIST))
    rec.update(_vec("wrench_", wrench, _WRENCH))
    image_xy = np.full(2, np.nan) if decision.image_offset_mm is None else decision.image_offset_mm
    rec.update(_vec("image_", image_xy, ("dx_mm", "dy_mm")))
    rec.update(
        manipulability=float(manip),
        kappa=float(kappa),
        kappa_eff=verdict.kappa_eff,
        speed_ratio_cmd=float(np.max(np.abs(qdot_cmd) / limits)),
        speed_ratio_raw=float(np.max(np.abs(qdot_raw) / limits)) if all_finite(qdot_raw) else float("inf"),
        speed_scale=verdict.speed_scale,
        singularity_scale=verdict.singularity_scale,
        frame_age_s=float("nan") if decision.frame_age_s is None else decision.frame_age_s,
        safety_status=int(verdict.status),
        safety=verdict.status.names(),
    )
    return rec
