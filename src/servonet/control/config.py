"""Typed settings of the servo loop (``conf/control/*.yaml``).

Every number the loop, the safety supervisor and the admittance branch use
lives here, with its unit. The defaults are the thesis's (§4.3-4.5, ch. 5,
§6.3) where it gives one; the others are ours and say so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from hydra.core.config_store import ConfigStore

from servonet.control.image_xy import ImageXYConfig
from servonet.control.image_yaw import ImageYawConfig
from servonet.control.offset_law import DIRECTION_LAWS, OffsetLawConfig
from servonet.control.switching import SwitchingConfig
from servonet.devices import SETTING_RANGES, TCP_ANGULAR_SPEED_LIMIT_DEG_S, TCP_SPEED_LIMIT_MM_S
from servonet.errors import ConfigError
from servonet.validation import check_choice, check_each_in_range, check_length, check_range

__all__ = [
    "GainConfig",
    "GainsConfig",
    "SafetyConfig",
    "OffsetLawConfig",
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

    def __post_init__(self) -> None:
        check_range(self, "linear_mm_s", 0.0, TCP_SPEED_LIMIT_MM_S)
        check_range(self, "angular_deg_s", 0.0, TCP_ANGULAR_SPEED_LIMIT_DEG_S)


@dataclass
class GainsConfig:
    """One gain pair per network role (coarse collected at 15 mm/s, refine at 5 mm/s)."""

    coarse: GainConfig = field(default_factory=lambda: GainConfig(15.0, 2.0))
    refine: GainConfig = field(default_factory=lambda: GainConfig(5.0, 1.0))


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
            singularity becomes zero (> kappa_decelerate; ``.inf``: never; both
            ``.inf``: the singularity rule is off, the speed limits still hold).
        stale_frame_periods: a frame older than this many loop periods gives a
            zero command (4 x 50 ms: a USB endoscope delivers frames 1-3 camera
            periods late, up to ~133 ms at 30 fps, which 2 periods would halt).
        z_floor_margin_mm: the TCP may never go below z_a minus this, mm.
    """

    speed_limit_fraction: float = 1.0
    joint_margin_deg: float = 0.25
    halt_all_on_joint_limit: bool = True
    kappa_decelerate: float = 60.0
    kappa_hard_stop: float = 200.0
    stale_frame_periods: float = 4.0
    z_floor_margin_mm: float = 3.0

    def __post_init__(self) -> None:
        check_range(self, "speed_limit_fraction", 0.0, 1.0, lo_open=True)  # never past Table 3.1
        check_range(self, "joint_margin_deg", 0.0, 10.0)
        if not self.kappa_decelerate == self.kappa_hard_stop == math.inf:  # both inf: the rule is off
            check_range(self, "kappa_decelerate", 1.0)  # a condition number is >= 1
            if self.kappa_hard_stop != math.inf:  # inf: decelerate, never stop
                check_range(self, "kappa_hard_stop", self.kappa_decelerate, lo_open=True)
        check_range(self, "stale_frame_periods", 0.0, 10.0, lo_open=True)
        check_range(self, "z_floor_margin_mm", 0.0)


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

    def __post_init__(self) -> None:
        for name in ("mass", "damping"):
            check_length(self, name, 6)
        check_each_in_range(self, "mass", 0.0)
        check_each_in_range(self, "damping", 0.0, lo_open=True)  # backward Euler divides by D + M/dt
        for name in ("force_eps_n", "torque_eps_nm", "velocity_deadband", "switch_force_n", "handback_ramp_s"):
            check_range(self, name, 0.0)
        check_range(self, "switch_torque_nm", 0.0, allow_none=True)
        check_range(self, "max_linear_mm_s", 0.0, TCP_SPEED_LIMIT_MM_S)
        check_range(self, "max_angular_deg_s", 0.0, TCP_ANGULAR_SPEED_LIMIT_DEG_S)
        rot = np.asarray(self.sensor_to_ee, dtype=float)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise ConfigError(f"AdmittanceConfig.sensor_to_ee={self.sensor_to_ee} must be a 3x3 rotation (det +1)")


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
        success_yaw_threshold_deg: the success rule's yaw part (issue 12), deg, or null
            (default: position only): with it, ``reached`` also needs the final yaw error (the
            fingers against the die's faces, modulo 90°, :mod:`servonet.control.summary`) at
            most this. The issue's goal is p95 <= 1 deg.
        eta_linear: renormalize threshold on the network's linear part.
        eta_angular: renormalize threshold on the network's angular part.
        presence_threshold: "no target, no motion" gate (thesis ch. 7): when the
            norm of the network's raw linear output is below it, the twist is
            zero. Unitless (labels are unit vectors; blank-frame labels are 0);
            0 disables the gate. 0.25 lies in the gap measured on the demo's
            coarse net: blank tables give at most 0.13, a die in view at least
            0.48 (from z = 310, the highest start; 0.67 from z <= 250). The
            fallback of a policy without a measured gate (next key).
        presence_from_policy: use each exported policy's own gate, measured on
            its data at export (policy.json ``presence``,
            :mod:`servonet.deploy.presence`), where it has one; false = always
            ``presence_threshold``.
        presence_release_fraction: the gate's hysteresis (:mod:`servonet.control.presence`): once
            the gate has let the arm move, it keeps moving while the norm is at least this x the
            gate, and never below the policy's measured ``blank_max`` (its largest norm on a blank
            training frame); under it, held until the full gate is reached again. 1 = the plain gate.
        dls: damped least squares (true) or the plain inverse (false, §6.3.3).
        damping: DLS lambda, dimensionless: it acts on the unit-consistent
            Jacobian (linear rows divided by ``length_scale_mm``), whose
            singular values are rad-like, so lambda = 0.03 caps the joint-rate
            gain at 1 / (2 * 0.03) ~ 16.7 rad/s per unit of scaled twist.
        length_scale_mm: characteristic length L of the unit-consistent
            Jacobian, mm.
        ema_alpha: EMA smoothing coefficient (eq. 4.10), after saturation.
        hold_orientation_gain_per_s: while a policy trained with rotation (or ``image_yaw``) turns
            the yaw, the x and y rotations are driven back to the working orientation (the first
            tick's) from FK at this rate, 1/s (ours; :mod:`servonet.control.orientation`); 0 leaves
            them to the damped inverse's drift. A loop that does not turn is not held.
        vel_timeout_periods: the robot's velocity watchdog (SetVelTimeout), in
            loop periods: ``run_episode`` sets it to ``vel_timeout_periods * dt_s``
            before the first command (2-3: one late tick does not stop the arm,
            a dead loop stops it within 3 periods). The one source of the
            watchdog of a servo run; the robot groups only hold its value at activation.
        max_steps: the episode ends after this many ticks.
        max_duration_s: ... or after this much time on the rig's clock, s.
        ort_threads: onnxruntime intra-op threads for the policies.
        gains: the direction head's speeds (the thesis law), per network role; ``angular_deg_s``
            is the yaw rate of a policy trained with rotation (the sign of its angular z output).
        offset: the offset head's proportional law.
        direction_law: how fast a direction network drives: ``gains`` (the thesis: its unit
            direction at the role's constant speed) or ``fk_height`` (ours, issue 12: the
            offset left along that direction from FK's height above z_a, :func:`direction_offset`,
            driven by ``offset``'s proportional law: the cap far away, exponential convergence near).
        image_yaw: the yaw servoed from the die's edges in the frame (ours, issue 12,
            :mod:`servonet.control.image_yaw`); off by default.
        image_xy: the last millimetres' lateral offset from the die's image and the policy's
            reference view (ours, issue 12, :mod:`servonet.control.image_xy`); off by default.
        direction_min_descent: with ``fk_height``, the least downward component of the unit direction
            it applies to (dimensionless, (0, 1]); a flatter direction keeps ``gains``.
        mount_correction: a ``servonet-calibrate`` JSON file: every frame is shifted by its
            correction at the TCP's height before the networks see it (the record keeps the
            camera's frame); null: none. Checked (file, frame size) before the arm moves.
    """

    dt_s: float = 0.05
    arrival_z_mm: float = 17.0
    success_threshold_mm: float = 1.0
    success_yaw_threshold_deg: float | None = None
    eta_linear: float = 0.01
    eta_angular: float = 0.1
    presence_threshold: float = 0.25
    presence_from_policy: bool = True
    presence_release_fraction: float = 0.5
    dls: bool = True
    damping: float = 0.03
    length_scale_mm: float = 100.0
    ema_alpha: float = 0.5
    hold_orientation_gain_per_s: float = 5.0
    vel_timeout_periods: float = 2.5
    max_steps: int = 3000
    max_duration_s: float = 150.0
    ort_threads: int = 1
    mount_correction: str | None = None
    gains: GainsConfig = field(default_factory=GainsConfig)
    offset: OffsetLawConfig = field(default_factory=OffsetLawConfig)
    image_yaw: ImageYawConfig = field(default_factory=ImageYawConfig)
    image_xy: ImageXYConfig = field(default_factory=ImageXYConfig)
    direction_law: str = "gains"
    direction_min_descent: float = 0.3
    switching: SwitchingConfig = field(default_factory=SwitchingConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)

    def __post_init__(self) -> None:
        check_range(self, "dt_s", 0.001, 0.5)  # the Meca500's 1 ms cycle .. a loop that still servos
        for name in ("eta_linear", "eta_angular", "presence_threshold"):
            check_range(self, name, 0.0, 1.0)  # on unit-norm network outputs
        check_range(self, "presence_release_fraction", 0.0, 1.0, lo_open=True)
        check_range(self, "damping", 0.0)
        check_range(self, "length_scale_mm", 0.0, lo_open=True)
        check_range(self, "ema_alpha", 0.0, 1.0, lo_open=True)
        check_range(self, "hold_orientation_gain_per_s", 0.0, 10.0)  # K dt <= 0.5 at 50 ms
        check_range(self, "vel_timeout_periods", 1.0, lo_open=True)  # the watchdog outlasts one tick
        lo, hi = SETTING_RANGES["SetVelTimeout"]
        timeout_s = self.vel_timeout_periods * self.dt_s
        if not lo <= timeout_s <= hi:
            raise ConfigError(
                f"ControlConfig.vel_timeout_periods * dt_s = {self.vel_timeout_periods} * {self.dt_s} = "
                f"{timeout_s:g} s: the Meca500 accepts a velocity timeout in [{lo:g}, {hi:g}] s"
            )
        check_range(self, "success_yaw_threshold_deg", 0.0, 45.0, lo_open=True, allow_none=True)  # 45: any yaw
        check_range(self, "max_steps", 1)
        check_range(self, "max_duration_s", 0.0, lo_open=True)
        check_range(self, "ort_threads", 1)
        check_choice(self, "direction_law", DIRECTION_LAWS)
        check_range(self, "direction_min_descent", 0.0, 1.0, lo_open=True)
        if self.offset.aim_below_mm >= self.safety.z_floor_margin_mm:
            raise ConfigError(
                f"ControlConfig.offset.aim_below_mm={self.offset.aim_below_mm} must be below "
                f"safety.z_floor_margin_mm={self.safety.z_floor_margin_mm}: the law would aim under the safety floor"
            )


def register(cs: ConfigStore) -> None:
    """Stores ``control/default_schema``."""
    cs.store(group="control", name="default_schema", node=ControlConfig)
