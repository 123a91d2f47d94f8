"""Typed config schema of the simulated world (``conf/world/sim.yaml``).

Camera mount and optics, LEDs, scene camera, table, lighting, die, gripper and randomization.

Stored as ``world/sim_schema`` by :func:`servonet.sim.config.register`. Units
are in the field names (mm, deg, s, px).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from servonet.sim.variation_config import RandomizeConfig

__all__ = [
    "DieConfig",
    "EndoscopeConfig",
    "GripperConfig",
    "LedConfig",
    "LightingConfig",
    "SceneCameraConfig",
    "TableConfig",
    "WorldConfig",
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
class WorldConfig:
    """The simulated world (``conf/world/sim.yaml``).

    Attributes:
        kind: always ``sim``.
        substep_s: fixed integration step of the simulated clock, s.
        realtime: whether ``SimClock.sleep`` also waits wall time.
        randomize: the world's variation, one node per factor
            (:class:`servonet.sim.variation_config.RandomizeConfig`).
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
