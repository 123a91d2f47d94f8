"""Typed settings of the servo loop (``conf/control/*.yaml``).

Every number the loop, the safety supervisor and the admittance branch use
lives here, with its unit. The defaults are the thesis's (§4.3-4.5, ch. 5,
§6.3) where it gives one; the others are ours and say so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore

__all__ = [
    "GainConfig",
    "GainsConfig",
    "SwitchingConfig",
    "SafetyConfig",
    "AdmittanceConfig",
    "ControlConfig",
    "register",
]


@dataclass
class GainConfig:
    """Speeds that turn a renormalized (unit) network twist into a command.

    Attributes:
        linear_mm_s: TCP speed for a unit linear direction, mm/s.
        angular_deg_s: TCP angular speed for a unit angular direction, deg/s.
    """

    linear_mm_s: float = 15.0
    angular_deg_s: float = 2.0


@dataclass
class GainsConfig:
    """One gain pair per network role (coarse collected at 15 mm/s, refine at 5 mm/s)."""

    coarse: GainConfig = field(default_factory=lambda: GainConfig(15.0, 2.0))
    refine: GainConfig = field(default_factory=lambda: GainConfig(5.0, 1.0))


@dataclass
class SwitchingConfig:
    """Coarse/refine choice by TCP z (thesis §6.2) with a hysteresis band.

    Attributes:
        refine_below_mm: h; refine takes over once z <= h, mm.
        hysteresis_mm: coarse comes back only once z > h + hysteresis, mm.
    """

    refine_below_mm: float = 40.0
    hysteresis_mm: float = 5.0


@dataclass
class SafetyConfig:
    """The safety supervisor's thresholds (MoveIt Servo's rules).

    Attributes:
        speed_limit_fraction: fraction of the Table 3.1 joint speed limits that
            the uniform scale factor enforces (1.0 = nominal).
        joint_margin_deg: a joint this close to its range end may not move
            further toward it, deg. Small by default: at the arrival height
            q5 works within a few degrees of its range end.
        halt_all_on_joint_limit: true stops every joint (direction kept, as
            MoveIt Servo in Cartesian mode); false zeroes only the offending ones.
        kappa_decelerate: condition number where deceleration starts
            (dimensionless, on the unit-consistent Jacobian, damped as the
            inverse in use sees it, see ``servonet.control.safety``).
        kappa_hard_stop: condition number where the command toward the
            singularity becomes zero.
        stale_frame_periods: a frame older than this many loop periods gives a
            zero command.
        z_floor_margin_mm: the TCP may never go below z_a minus this, mm.
    """

    speed_limit_fraction: float = 1.0
    joint_margin_deg: float = 0.25
    halt_all_on_joint_limit: bool = True
    kappa_decelerate: float = 60.0
    kappa_hard_stop: float = 200.0
    stale_frame_periods: float = 2.0
    z_floor_margin_mm: float = 3.0


@dataclass
class AdmittanceConfig:
    """The admittance-like branch (thesis ch. 5, §6.3.4), SI units inside.

    Attributes:
        enabled: whether a force sensor reading can take over from the CNN.
        mass: diagonal M, kg (linear axes) and kg*m^2 (angular axes), 6 values.
        damping: diagonal D, N*s/m (linear) and N*m*s/rad (angular), 6 values;
            steady state v = F / D.
        force_eps_n: per-axis force gate f_eps, N.
        torque_eps_nm: per-axis torque gate tau_eps, N*m.
        velocity_deadband: v_eps on every axis, m/s and rad/s.
        switch_force_n: f_S; engaged while ||f_bar|| > f_S, N.
        switch_torque_nm: tau_S; when set, also engaged while ||tau_bar|| > tau_S
            (the thesis's future work), N*m; null disables it.
        max_linear_mm_s: clip on the admittance linear speed, mm/s.
        max_angular_deg_s: clip on the admittance angular speed, deg/s.
        sensor_to_ee: 3x3 rotation from the sensor frame to the EE (TCP) frame.
        handback_ramp_s: after disengaging, the CNN twist is blended in over
            this time, so the command does not jump, s.
    """

    enabled: bool = True
    mass: list[float] = field(default_factory=lambda: [1.0] * 6)
    damping: list[float] = field(default_factory=lambda: [100.0] * 6)
    force_eps_n: float = 0.5
    torque_eps_nm: float = 0.5
    velocity_deadband: float = 1e-4
    switch_force_n: float = 1.0
    switch_torque_nm: float | None = None
    max_linear_mm_s: float = 30.0
    max_angular_deg_s: float = 15.0
    sensor_to_ee: list[list[float]] = field(
        default_factory=lambda: [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    )
    handback_ramp_s: float = 0.25


@dataclass
class ControlConfig:
    """The servo loop.

    Attributes:
        dt_s: loop period on the rig's clock, s.
        arrival_z_mm: z_a; zero velocity and done once TCP z <= z_a, mm. Never
            below the workspace's table plane plus clearance (refused before motion).
        success_threshold_mm: the success rule, the one home of its threshold
            (``servonet-servo`` and evaluation): an episode that stops at z_a has
            ``reached`` the die when the TCP-die xy distance is at most this, mm;
            farther, it stops ``arrived_off_target``.
        eta_linear: renormalize threshold on the network's linear part.
        eta_angular: renormalize threshold on the network's angular part.
        presence_threshold: "no target, no motion" gate (thesis ch. 7): when the
            norm of the network's raw linear output is below it, the twist is
            zero. Unitless (labels are unit vectors; blank-frame labels are 0);
            0 disables the gate. 0.25 lies in the gap measured on the demo's
            coarse net: blank tables give at most 0.13, a die in view at least
            0.48 (from z = 310, the highest start; 0.67 from z <= 250).
        dls: damped least squares (true) or the plain inverse (false, §6.3.3).
        damping: DLS lambda, dimensionless: it acts on the unit-consistent
            Jacobian (linear rows divided by ``length_scale_mm``), whose
            singular values are rad-like, so lambda = 0.03 caps the joint-rate
            gain at 1 / (2 * 0.03) ~ 16.7 rad/s per unit of scaled twist.
        length_scale_mm: characteristic length L of the unit-consistent
            Jacobian, mm.
        ema_alpha: EMA smoothing coefficient (eq. 4.10), after saturation.
        vel_timeout_periods: the robot's velocity watchdog (SetVelTimeout), in
            loop periods: ``run_episode`` sets it to ``vel_timeout_periods * dt_s``
            before the first command (2-3: one late tick does not stop the arm,
            a dead loop stops it within 3 periods). The one source of the
            watchdog of a servo run; the robot groups only hold its value at activation.
        max_steps: the episode ends after this many ticks.
        max_duration_s: ... or after this much time on the rig's clock, s.
        ort_threads: onnxruntime intra-op threads for the policies.
    """

    dt_s: float = 0.05
    arrival_z_mm: float = 17.0
    success_threshold_mm: float = 1.0
    eta_linear: float = 0.01
    eta_angular: float = 0.1
    presence_threshold: float = 0.25
    dls: bool = True
    damping: float = 0.03
    length_scale_mm: float = 100.0
    ema_alpha: float = 0.5
    vel_timeout_periods: float = 2.5
    max_steps: int = 3000
    max_duration_s: float = 150.0
    ort_threads: int = 1
    gains: GainsConfig = field(default_factory=GainsConfig)
    switching: SwitchingConfig = field(default_factory=SwitchingConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)


def register(cs: ConfigStore) -> None:
    """Stores ``control/default_schema``."""
    cs.store(group="control", name="default_schema", node=ControlConfig)
