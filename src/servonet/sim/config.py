"""Typed config schemas of the simulated world, robot, camera and force sensor.

Each group option has its own schema, stored under ``<group>/sim_schema`` (and
``force_sensor/none_schema``); the YAML option starts with
``defaults: [sim_schema, _self_]``, so a mistyped key fails at composition.
Units are in the field names (mm, deg, s, N, N*m).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

__all__ = [
    "EndoscopeConfig",
    "LedConfig",
    "SceneCameraConfig",
    "TableConfig",
    "LightingConfig",
    "DieConfig",
    "GripperConfig",
    "RandomizeConfig",
    "WorldConfig",
    "SimRobotConfig",
    "SimCameraConfig",
    "WrenchSegment",
    "SimForceSensorConfig",
    "NoForceSensorConfig",
    "RenderConfig",
    "register",
]


@dataclass
class EndoscopeConfig:
    """The endoscope on the tool, looking along the tool x axis.

    Attributes:
        width_px, height_px: image size, px.
        fov_diag_deg: nominal (diagonal) field of view, deg; MuJoCo's vertical
            ``fovy`` is derived from it and the aspect ratio.
        offset_tool_mm: lens position in the TCP (tool) frame, mm; negative x is
            up (towards the flange side) at orientation [0, 90, 0].
        tilt_deg: rotation of the optical axis about the tool y axis, deg
            (positive tilts the view towards +tool z, i.e. base +x).
        znear_mm: near clipping distance, mm.
    """

    width_px: int = 640
    height_px: int = 480
    fov_diag_deg: float = 67.0
    offset_tool_mm: list[float] = field(default_factory=lambda: [-26.0, 0.0, 0.0])
    tilt_deg: float = 0.0
    znear_mm: float = 1.0


@dataclass
class LedConfig:
    """The LED ring of the endoscope, a spotlight moving with the camera.

    Attributes:
        diffuse: RGB diffuse intensity in [0, 1].
        cutoff_deg: spot half-angle, deg.
        exponent: spot fall-off exponent.
        attenuation: MuJoCo ``attenuation`` [constant, linear (1/m), quadratic (1/m^2)].
    """

    diffuse: list[float] = field(default_factory=lambda: [0.9, 0.9, 0.85])
    cutoff_deg: float = 70.0
    exponent: float = 2.0
    attenuation: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])


@dataclass
class SceneCameraConfig:
    """Fixed external camera for videos.

    Attributes:
        pos_mm: camera position in the base frame, mm.
        target_mm: point it looks at, mm.
        fovy_deg: vertical field of view, deg.
        width_px, height_px: image size, px.
    """

    pos_mm: list[float] = field(default_factory=lambda: [560.0, -460.0, 380.0])
    target_mm: list[float] = field(default_factory=lambda: [170.0, 0.0, 120.0])
    fovy_deg: float = 45.0
    width_px: int = 640
    height_px: int = 480


@dataclass
class TableConfig:
    """Textured table top at z = 0 (MuJoCo builtin texture).

    Attributes:
        size_mm: [length x, width y] of the table top, mm.
        builtin: MuJoCo builtin texture (``checker`` | ``gradient`` | ``flat``), or ``none``
            for an untextured rgb1 table (~40 % faster to render on software GL).
        rgb1, rgb2: texture colours in [0, 1].
        texrepeat: texture repeats per metre-sized unit [u, v].
        texture_px: texture resolution, px.
        centre_xy_mm: table centre in the base frame, mm.
    """

    size_mm: list[float] = field(default_factory=lambda: [800.0, 800.0])
    centre_xy_mm: list[float] = field(default_factory=lambda: [150.0, 0.0])
    builtin: str = "checker"
    rgb1: list[float] = field(default_factory=lambda: [0.32, 0.36, 0.42])
    rgb2: list[float] = field(default_factory=lambda: [0.26, 0.30, 0.35])
    texrepeat: list[float] = field(default_factory=lambda: [40.0, 40.0])
    texture_px: int = 256


@dataclass
class LightingConfig:
    """Room lights besides the endoscope LEDs.

    Attributes:
        overhead_diffuse: RGB of the directional overhead light.
        overhead_dir: its direction in the base frame.
        headlight_ambient, headlight_diffuse: MuJoCo's camera headlight RGB.
    """

    overhead_diffuse: list[float] = field(default_factory=lambda: [0.35, 0.35, 0.35])
    overhead_dir: list[float] = field(default_factory=lambda: [-0.3, 0.3, -1.0])
    headlight_ambient: list[float] = field(default_factory=lambda: [0.12, 0.12, 0.12])
    headlight_diffuse: list[float] = field(default_factory=lambda: [0.25, 0.25, 0.25])


@dataclass
class DieConfig:
    """The target: a white die with standard pips, five up.

    Attributes:
        size_mm: edge length, mm.
        rgba: body colour.
        pip_rgba: pip colour.
        pip_radius_mm: pip radius, mm.
        pip_spacing_mm: pip offset from the face centre along each face axis, mm.
        pip_proud_mm: how far the pips stand out of the faces, mm.
        pip_segments: sides of each pip, a regular-polygon prism mesh (>= 3); 28 matches
            the outline of a MuJoCo cylinder at a fraction of its vertex count.
    """

    size_mm: float = 16.0
    rgba: list[float] = field(default_factory=lambda: [0.97, 0.97, 0.95, 1.0])
    pip_rgba: list[float] = field(default_factory=lambda: [0.08, 0.08, 0.1, 1.0])
    pip_radius_mm: float = 1.5
    pip_spacing_mm: float = 4.2
    pip_proud_mm: float = 0.15
    pip_segments: int = 28


@dataclass
class GripperConfig:
    """Gripper body and fingertips, in the TCP frame.

    Attributes:
        finger_gap_mm: centre-to-centre distance of the fingertips along tool z, mm.
        finger_thickness_mm: fingertip size along the gap axis, mm.
        finger_width_mm: fingertip size along tool y, mm.
        finger_below_tcp_mm: how far the fingertips reach past the TCP along tool x, mm.
        rgba: gripper colour; finger_rgba: fingertip colour.
    """

    finger_gap_mm: float = 22.0
    finger_thickness_mm: float = 4.0
    finger_width_mm: float = 10.0
    finger_below_tcp_mm: float = 2.0
    rgba: list[float] = field(default_factory=lambda: [0.55, 0.56, 0.6, 1.0])
    finger_rgba: list[float] = field(default_factory=lambda: [0.15, 0.35, 0.75, 1.0])


@dataclass
class RandomizeConfig:
    """Domain randomization applied by ``SimWorld.randomize(rng)``.

    Attributes:
        enabled: whether the rig randomizes the world when it opens it.
        seed: seed of the rig's randomization generator.
        light_intensity: [min, max] factor on the LED and ambient intensity.
        light_color_jitter: +- per-channel jitter of the light colour.
        table_tint_jitter: +- per-channel jitter of the table tint.
        table_texrepeat_scale: [min, max] factor on the table texture repeat.
        die_tint_jitter: +- per-channel jitter of the die colour.
    """

    enabled: bool = False
    seed: int = 0
    light_intensity: list[float] = field(default_factory=lambda: [0.7, 1.2])
    light_color_jitter: float = 0.08
    table_tint_jitter: float = 0.15
    table_texrepeat_scale: list[float] = field(default_factory=lambda: [0.7, 1.4])
    die_tint_jitter: float = 0.06


@dataclass
class WorldConfig:
    """The simulated world (``conf/world/sim.yaml``).

    Attributes:
        kind: always ``sim``.
        substep_s: fixed integration step of the simulated clock, s.
        realtime: whether ``SimClock.sleep`` also waits wall time.
    """

    kind: str = "sim"
    substep_s: float = 0.002
    realtime: bool = False
    endoscope: EndoscopeConfig = field(default_factory=EndoscopeConfig)
    led: LedConfig = field(default_factory=LedConfig)
    scene_camera: SceneCameraConfig = field(default_factory=SceneCameraConfig)
    table: TableConfig = field(default_factory=TableConfig)
    lighting: LightingConfig = field(default_factory=LightingConfig)
    die: DieConfig = field(default_factory=DieConfig)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    randomize: RandomizeConfig = field(default_factory=RandomizeConfig)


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


@dataclass
class SimCameraConfig:
    """Simulated endoscope camera (``conf/camera/sim.yaml``).

    Attributes:
        kind: ``sim``.
        noise_std: std of Gaussian sensor noise, in 0-255 grey levels (0 = off).
        blur_sigma_px: Gaussian blur sigma, px (0 = off).
        seed: seed of the sensor noise.
    """

    kind: str = "sim"
    noise_std: float = 0.0
    blur_sigma_px: float = 0.0
    seed: int = 0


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
    """

    world: Any = MISSING
    pose: list[float] = field(default_factory=lambda: [255.0, 0.0, 190.0, 0.0, 90.0, 0.0])
    die: Optional[list[float]] = field(default_factory=lambda: [255.0, 0.0, 0.0])
    out: str = "view.png"
    view: str = "endoscope"
    joints_seed_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def register(cs: ConfigStore) -> None:
    """Stores the sim schemas (group options and the render root)."""
    cs.store(group="world", name="sim_schema", node=WorldConfig)
    cs.store(group="robot", name="sim_schema", node=SimRobotConfig)
    cs.store(group="camera", name="sim_schema", node=SimCameraConfig)
    cs.store(group="force_sensor", name="sim_schema", node=SimForceSensorConfig)
    cs.store(group="force_sensor", name="none_schema", node=NoForceSensorConfig)
    cs.store(name="render_schema", node=RenderConfig)
