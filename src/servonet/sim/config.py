"""Typed config schemas of the simulated robot, camera and force sensor, and their registration.

The world's schema is :class:`servonet.sim.world_config.WorldConfig`. Each group option has
its own schema, stored under ``<group>/sim_schema`` (and
``force_sensor/none_schema``); the YAML option starts with
``defaults: [sim_schema, _self_]``, so a mistyped key fails at composition.
Units are in the field names (mm, deg, s, N, N*m).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.devices import SETTING_RANGES
from servonet.paths import PathsConfig
from servonet.sim.world_config import WorldConfig
from servonet.validation import check_each_in_range, check_length, check_range

__all__ = [
    "SimRobotConfig",
    "SimCameraConfig",
    "WrenchSegment",
    "SimForceSensorConfig",
    "NoForceSensorConfig",
    "RenderConfig",
    "register",
]


@dataclass
class SimRobotConfig:
    """Kinematic Meca500 simulation (``conf/robot/sim.yaml``).

    Attributes:
        kind: ``sim``.
        joint_accel_deg_s2: (6,) joint accelerations, deg/s^2.
        joint_limit_margin_deg: velocity mode halts this far before a range limit, deg.
        vel_timeout_s: initial SetVelTimeout, s (valid 0.001-1).
        joint_vel_limit_percent: initial SetJointVelLimit, %.
        cart_lin_vel_mm_s: initial SetCartLinVel, mm/s.
        cart_lin_acc_mm_s2: MoveLin linear acceleration, mm/s^2.
        cart_ang_vel_deg_s: MoveLin angular speed limit, deg/s.
        cart_ang_acc_deg_s2: MoveLin angular acceleration, deg/s^2.
        move_lin_ik_period_s: queued moves are evaluated lazily (at reads and renders)
            and at least this often, s: bounds the IK seed gap of MoveLin and how late a
            path leaving the workspace is noticed (0 = every substep).
        rate_difference_s: time step of the central difference that gives the joint
            rates of a queued move (and so GetRtCartVel), s.
        encoder_noise_deg: std of the Gaussian noise on joint reads, deg.
        seed: seed of the encoder noise.
        start_activated: whether the arm starts activated and homed.
        initial_joints_deg: (6,) starting joint angles, deg.
    """

    kind: str = "sim"
    joint_accel_deg_s2: list[float] = field(default_factory=lambda: [600.0, 600.0, 720.0, 1200.0, 1200.0, 2000.0])
    joint_limit_margin_deg: float = 0.5
    vel_timeout_s: float = 0.05
    joint_vel_limit_percent: float = 100.0
    cart_lin_vel_mm_s: float = 50.0
    cart_lin_acc_mm_s2: float = 200.0
    cart_ang_vel_deg_s: float = 45.0
    cart_ang_acc_deg_s2: float = 180.0
    move_lin_ik_period_s: float = 0.05
    rate_difference_s: float = 0.001
    encoder_noise_deg: float = 0.0
    seed: int = 0
    start_activated: bool = True
    initial_joints_deg: list[float] = field(default_factory=lambda: [0.0] * 6)

    def __post_init__(self) -> None:
        check_length(self, "joint_accel_deg_s2", 6)
        check_each_in_range(self, "joint_accel_deg_s2", 0.0, lo_open=True)
        check_length(self, "initial_joints_deg", 6)
        check_range(self, "joint_limit_margin_deg", 0.0, 10.0)
        check_range(self, "vel_timeout_s", *SETTING_RANGES["SetVelTimeout"])
        check_range(self, "joint_vel_limit_percent", *SETTING_RANGES["SetJointVelLimit"])
        check_range(self, "cart_lin_vel_mm_s", *SETTING_RANGES["SetCartLinVel"])
        check_range(self, "cart_ang_vel_deg_s", *SETTING_RANGES["SetCartAngVel"])
        for name in ("cart_lin_acc_mm_s2", "cart_ang_acc_deg_s2", "rate_difference_s"):
            check_range(self, name, 0.0, lo_open=True)
        check_range(self, "move_lin_ik_period_s", 0.0)
        check_range(self, "encoder_noise_deg", 0.0)


@dataclass
class SimCameraConfig:
    """Simulated endoscope camera (``conf/camera/sim.yaml``).

    The world's camera factor (``world.randomize.camera``), when drawn, replaces
    ``noise_std`` and ``blur_sigma_px``; frame latency is the world's latency factor.

    Attributes:
        kind: ``sim``.
        noise_std: std of Gaussian sensor noise, in 0-255 grey levels (0 = off).
        blur_sigma_px: Gaussian blur sigma, px (0 = off).
        seed: seed of the sensor noise (combined with the world's seed at every draw).
        exposure_s: exposure time, s: the frame integrates the motion over it
            (:mod:`servonet.sim.exposure`); 0 = instantaneous (the default: every dataset and
            test so far was rendered so, and each exposed frame costs ``exposure_samples``
            renders). A USB endoscope under its LED ring runs auto-exposure at up to one frame
            period (1/30 s) and typically ~1/60 s: ``camera.exposure_s=0.0167``.
        exposure_samples: renders averaged over the exposure (>= 2); enough that the blur
            length ``v * exposure_s * px/mm`` is no more than ~2 px per sample.
    """

    kind: str = "sim"
    noise_std: float = 0.0
    blur_sigma_px: float = 0.0
    seed: int = 0
    exposure_s: float = 0.0
    exposure_samples: int = 8

    def __post_init__(self) -> None:
        check_range(self, "noise_std", 0.0)
        check_range(self, "blur_sigma_px", 0.0)
        check_range(self, "exposure_s", 0.0, 0.1)  # up to three frame periods at 30 fps
        check_range(self, "exposure_samples", 2, 64)


@dataclass
class WrenchSegment:
    """One scripted wrench in the sensor frame, active on [t_start_s, t_end_s].

    Attributes:
        t_start_s, t_end_s: activity window on the simulated clock, s.
        force_n: (3,) force, N. torque_nm: (3,) torque, N*m.
        ramp_s: linear ramp-in and ramp-out time, s (0 = step).
    """

    t_start_s: float = 0.0
    t_end_s: float = 0.0
    force_n: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    torque_nm: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    ramp_s: float = 0.0


@dataclass
class SimForceSensorConfig:
    """Simulated force/torque sensor (``conf/force_sensor/sim.yaml``).

    Attributes:
        kind: ``sim``.
        segments: scripted wrench profile (summed where they overlap).
        noise_force_n, noise_torque_nm: Gaussian noise std, N and N*m.
        bias_force_n, bias_torque_nm: constant offsets (3,), N and N*m.
        seed: seed of the noise.
    """

    kind: str = "sim"
    segments: list[WrenchSegment] = field(default_factory=list)
    noise_force_n: float = 0.0
    noise_torque_nm: float = 0.0
    bias_force_n: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    bias_torque_nm: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    seed: int = 0


@dataclass
class NoForceSensorConfig:
    """No force sensor (``conf/force_sensor/none.yaml``)."""

    kind: str = "none"


@dataclass
class RenderConfig:
    """``servonet-render``: one endoscope (and/or scene) image of a pose.

    Attributes:
        pose: TCP pose [x, y, z (mm), alpha, beta, gamma (deg)].
        die: die placement [x_mm, y_mm, yaw_deg], or null for none.
        out: output PNG path; the scene view of ``view=both`` gets ``_scene`` appended.
        view: ``endoscope`` | ``scene`` | ``both``.
        joints_seed_deg: IK seed, deg.
        paths: where servonet writes (``conf/paths``).
    """

    world: Any = MISSING
    pose: list[float] = field(default_factory=lambda: [255.0, 0.0, 190.0, 0.0, 90.0, 0.0])
    die: list[float] | None = field(default_factory=lambda: [255.0, 0.0, 0.0])
    out: str = "view.png"
    view: str = "endoscope"
    joints_seed_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    paths: PathsConfig = MISSING


def register(cs: ConfigStore) -> None:
    """Stores the sim schemas (group options and the render root)."""
    cs.store(group="world", name="sim_schema", node=WorldConfig)
    cs.store(group="robot", name="sim_schema", node=SimRobotConfig)
    cs.store(group="camera", name="sim_schema", node=SimCameraConfig)
    cs.store(group="force_sensor", name="sim_schema", node=SimForceSensorConfig)
    cs.store(group="force_sensor", name="none_schema", node=NoForceSensorConfig)
    cs.store(name="render_schema", node=RenderConfig)
