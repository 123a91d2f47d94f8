"""Safety supervisor: MoveIt Servo's rules, applied to joint rates (deg/s).

Each rule is a small function, tested on its own; :class:`SafetySupervisor`
chains them once per tick and reports one :class:`SafetyStatus` bit per rule
that acted, recorded per step. Rules that halt (zero command) reset the EMA
upstream; scaling rules keep the direction of the command.

Singularity rule. Condition numbers are taken on the unit-consistent Jacobian
(linear rows divided by L). The inverse in use decides how badly conditioning
hurts: DLS inverts ``J J^T + lambda^2 I``, so the rule uses
``kappa_eff = sqrt((s_max^2 + lambda^2) / (s_min^2 + lambda^2))`` (= kappa for
the plain inverse, lambda = 0). As in MoveIt Servo it acts only on motion that
approaches the singularity: the condition number one tick ahead along the
commanded joint rates is compared with the current one.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from servonet.control.config import SafetyConfig
from servonet.kinematics import MECA500, ArmModel, geometric_jacobian, tcp_velocity, unit_consistent_jacobian

__all__ = [
    "SafetyStatus",
    "ENDING",
    "SafetyVerdict",
    "SafetySupervisor",
    "uniform_speed_scale",
    "joint_limit_violations",
    "effective_condition_number",
    "singularity_scale",
    "all_finite",
]


class SafetyStatus(enum.IntFlag):
    """One bit per rule; the record stores the integer and the names."""

    OK = 0
    SPEED_SCALED = 1
    """Uniform scale factor < 1 applied for the joint speed limits."""
    JOINT_LIMIT = 2
    """A joint inside its margin was commanded further toward its limit."""
    SINGULARITY_DECEL = 4
    """Approaching a singularity between the decelerate and hard-stop thresholds."""
    SINGULARITY_STOP = 8
    """Approaching a singularity beyond the hard-stop threshold: zero command."""
    NONFINITE = 16
    """NaN/inf in an input or the command: stop and end the run."""
    STALE_FRAME = 32
    """The newest camera frame is older than the allowed age: zero command."""
    Z_FLOOR = 64
    """The TCP is (or would next tick be) below the floor (the higher of z_a minus the margin and the
    table plane plus its clearance): zero command."""
    COMMAND_FAILED = 128
    """The robot refused a velocity command: stop and end the run."""

    def names(self) -> str:
        """``"SPEED_SCALED|JOINT_LIMIT"`` style; ``"OK"`` when no bit is set."""
        if not self:
            return "OK"
        return "|".join(str(m.name) for m in SafetyStatus if m and m in self)


ENDING = SafetyStatus.NONFINITE | SafetyStatus.COMMAND_FAILED | SafetyStatus.Z_FLOOR
"""Bits that end the episode."""


def uniform_speed_scale(qdot_deg_s: np.ndarray, limits_deg_s: np.ndarray) -> tuple[np.ndarray, float]:
    """Scales all joint rates by one factor so each is within its limit.

    Args:
        qdot_deg_s: (6,) joint rates, deg/s.
        limits_deg_s: (6,) positive speed limits, deg/s.

    Returns:
        ``(scaled (6,) deg/s, factor in (0, 1])``; the direction is kept.
    """
    ratio = float(np.max(np.abs(qdot_deg_s) / limits_deg_s))
    factor = 1.0 if ratio <= 1.0 else 1.0 / ratio
    return qdot_deg_s * factor, factor


def joint_limit_violations(
    q_deg: np.ndarray, qdot_deg_s: np.ndarray, limits_deg: np.ndarray, margin_deg: float
) -> np.ndarray:
    """Joints inside their margin that are commanded further toward the limit.

    Args:
        q_deg: (6,) joint positions, deg.
        qdot_deg_s: (6,) commanded joint rates, deg/s.
        limits_deg: (6, 2) ``[min, max]`` ranges, deg.
        margin_deg: margin inside each range end, deg.

    Returns:
        (6,) bool mask of offending joints.
    """
    low = (q_deg <= limits_deg[:, 0] + margin_deg) & (qdot_deg_s < 0)
    high = (q_deg >= limits_deg[:, 1] - margin_deg) & (qdot_deg_s > 0)
    return low | high


def effective_condition_number(jac_uc: np.ndarray, damping: float) -> float:
    """Condition number of the system the inverse actually solves.

    Args:
        jac_uc: (6, 6) unit-consistent Jacobian (dimensionless singular values).
        damping: DLS lambda (0 for the plain inverse), same units.

    Returns:
        ``sqrt((s_max^2 + lambda^2) / (s_min^2 + lambda^2))``; inf when singular
        and undamped.
    """
    sv = np.linalg.svd(jac_uc, compute_uv=False)
    den = sv[-1] ** 2 + damping**2
    return float(np.inf) if den <= 0 else float(np.sqrt((sv[0] ** 2 + damping**2) / den))


def singularity_scale(kappa: float, approaching: bool, decelerate: float, hard_stop: float) -> float:
    """MoveIt Servo's linear deceleration between two condition-number thresholds.

    Returns:
        1 when moving away or ``kappa <= decelerate``; 0 at or beyond
        ``hard_stop``; linear in between.
    """
    if not approaching or kappa <= decelerate:
        return 1.0
    if kappa >= hard_stop:
        return 0.0
    return float(1.0 - (kappa - decelerate) / (hard_stop - decelerate))


def all_finite(*arrays: np.ndarray | float | None) -> bool:
    """Whether every given array/number (``None`` skipped) is finite everywhere."""
    return all(a is None or bool(np.all(np.isfinite(a))) for a in arrays)


@dataclass(frozen=True)
class SafetyVerdict:
    """What the supervisor let through.

    Attributes:
        qdot_deg_s: (6,) joint rates allowed, deg/s (zero when halted).
        status: the rules that acted.
        halted: whether a rule zeroed the whole command (the EMA is reset).
        speed_scale: uniform speed factor applied (1 = none).
        singularity_scale: singularity factor applied (1 = none).
        kappa_eff: condition number the singularity rule saw.
    """

    qdot_deg_s: np.ndarray
    status: SafetyStatus
    halted: bool = False
    speed_scale: float = 1.0
    singularity_scale: float = 1.0
    kappa_eff: float = float("nan")

    @property
    def ends_run(self) -> bool:
        """Whether the episode must end."""
        return bool(self.status & ENDING)


class SafetySupervisor:
    """Chains the rules on one tick's joint-rate command.

    Args:
        cfg: thresholds.
        dt_s: loop period, s (stale-frame age, one-tick-ahead predictions).
        z_floor_mm: the TCP's lowest z, mm: :func:`servonet.workspace.episode_floor`,
            the higher of z_a minus ``cfg.z_floor_margin_mm`` and the table plane plus
            its clearance (so no arrival height sends the TCP into the table).
        length_scale_mm: L of the unit-consistent Jacobian, mm.
        damping: lambda of the inverse in use (0 for the plain inverse).
        arm: the arm model (joint ranges and Table 3.1 speeds).
    """

    def __init__(
        self,
        cfg: SafetyConfig,
        dt_s: float,
        *,
        z_floor_mm: float,
        length_scale_mm: float,
        damping: float,
        arm: ArmModel = MECA500,
    ):
        self.cfg = cfg
        self.dt_s = dt_s
        self.z_floor_mm = float(z_floor_mm)
        self.length_scale_mm = length_scale_mm
        self.damping = damping
        self.arm = arm
        self.speed_limits_deg_s = arm.joint_speed_limits_deg_s * cfg.speed_limit_fraction

    def _kappa_eff(self, q_deg: np.ndarray, jac_uc: np.ndarray | None = None) -> float:
        if jac_uc is None:
            jac_uc = unit_consistent_jacobian(geometric_jacobian(q_deg, self.arm), self.length_scale_mm)
        return effective_condition_number(jac_uc, self.damping)

    def check(
        self,
        q_deg: np.ndarray,
        qdot_deg_s: np.ndarray,
        tcp_z_mm: float,
        frame_age_s: float | None,
        inputs: tuple = (),
        jac_uc: np.ndarray | None = None,
    ) -> SafetyVerdict:
        """Applies every rule, halting rules first.

        Args:
            q_deg: (6,) measured joint positions, deg.
            qdot_deg_s: (6,) joint rates from the inverse, deg/s.
            tcp_z_mm: measured TCP z, mm.
            frame_age_s: age of the camera frame on the rig's clock, s; None
                when no frame drives this tick (admittance branch).
            inputs: other arrays that must be finite (network output, wrench).
            jac_uc: the unit-consistent Jacobian at ``q_deg`` when already computed.

        Returns:
            The verdict with the allowed joint rates.
        """
        zero = np.zeros(6)
        qdot = np.asarray(qdot_deg_s, dtype=float)
        if not all_finite(q_deg, qdot, tcp_z_mm, *inputs):
            return SafetyVerdict(zero, SafetyStatus.NONFINITE, True)
        if frame_age_s is not None and frame_age_s > self.cfg.stale_frame_periods * self.dt_s:
            return SafetyVerdict(zero, SafetyStatus.STALE_FRAME, True)
        vz_mm_s = tcp_velocity(q_deg, qdot, self.arm)[2]
        if tcp_z_mm < self.z_floor_mm or (vz_mm_s < 0 and tcp_z_mm + vz_mm_s * self.dt_s < self.z_floor_mm):
            return SafetyVerdict(zero, SafetyStatus.Z_FLOOR, True)
        status = SafetyStatus.OK
        bad = joint_limit_violations(q_deg, qdot, self.arm.joint_limits_deg, self.cfg.joint_margin_deg)
        if bad.any():
            status |= SafetyStatus.JOINT_LIMIT
            if self.cfg.halt_all_on_joint_limit:
                return SafetyVerdict(zero, status, True)
            qdot = np.where(bad, 0.0, qdot)
        kappa = self._kappa_eff(q_deg, jac_uc)
        approaching = self._kappa_eff(q_deg + qdot * self.dt_s) > kappa
        sing = singularity_scale(kappa, approaching, self.cfg.kappa_decelerate, self.cfg.kappa_hard_stop)
        if sing == 0.0:
            return SafetyVerdict(zero, status | SafetyStatus.SINGULARITY_STOP, True, 1.0, 0.0, kappa)
        if sing < 1.0:
            status |= SafetyStatus.SINGULARITY_DECEL
            qdot = qdot * sing
        qdot, speed = uniform_speed_scale(qdot, self.speed_limits_deg_s)
        if speed < 1.0:
            status |= SafetyStatus.SPEED_SCALED
        return SafetyVerdict(qdot, status, False, speed, sing, kappa)
