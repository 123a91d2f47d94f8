"""MJCF of the simulated Meca500 cell, generated from the kinematics DH table.

One body per DH joint, one hinge about the body's z axis, so that MuJoCo's
``qpos`` (rad) is the Meca500 joint vector (deg) converted, and the ``tcp``
site's pose equals :func:`servonet.kinematics.forward_kinematics`.

Body ``link{i}`` carries the frame ``T_{i-1}^0 Rz(theta_i)``: its placement in
its parent is ``Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) Rz(offset_i)``. The
``tool`` body (child of ``link6``) is the TCP frame; the gripper, fingertips,
endoscope camera and its LED spotlight hang on it.

Units: MuJoCo works in metres. :func:`mm_to_m` / :func:`m_to_mm` are the one
place where lengths change unit; every other module calls them.
"""

from __future__ import annotations

import math

import numpy as np

from servonet.errors import ConfigError
from servonet.kinematics import (
    MECA500,
    MECA500_FLANGE,
    ArmModel,
    dh_transform,
    euler_xyz_to_matrix,
)
from servonet.sim.config import WorldConfig

__all__ = [
    "mm_to_m",
    "m_to_mm",
    "endoscope_fovy_deg",
    "endoscope_intrinsics",
    "build_mjcf",
    "DIE_BODY",
    "TCP_SITE",
    "ENDOSCOPE_CAMERA",
    "SCENE_CAMERA",
    "LED_LIGHT",
    "TABLE_MATERIAL",
    "ARM_GEOM_GROUP",
    "DIE_FACE_PIPS",
]

_M_PER_MM = 1e-3

DIE_BODY = "die"
TCP_SITE = "tcp"
FLANGE_SITE = "flange"
ENDOSCOPE_CAMERA = "endoscope"
SCENE_CAMERA = "scene"
LED_LIGHT = "led"
AMBIENT_LIGHT = "ambient"
TABLE_MATERIAL = "table"
PIP_MESH = "pip"

# MJCF geom group of the arm's links and base. They sit behind the endoscope, never in
# its view, so the endoscope renders without this group (saves their vertex work);
# the scene camera shows it (MuJoCo's default visible groups are 0-2).
ARM_GEOM_GROUP = 1

# Standard die: opposite faces sum to 7, five up. Face normal (die frame) -> pip count.
DIE_FACE_PIPS: dict[tuple[int, int, int], int] = {
    (0, 0, 1): 5,
    (0, 0, -1): 2,
    (1, 0, 0): 1,
    (-1, 0, 0): 6,
    (0, 1, 0): 3,
    (0, -1, 0): 4,
}

# Pip positions on a face in units of the pip spacing (u, v).
_PIP_LAYOUT: dict[int, list[tuple[int, int]]] = {
    1: [(0, 0)],
    2: [(-1, -1), (1, 1)],
    3: [(-1, -1), (0, 0), (1, 1)],
    4: [(-1, -1), (-1, 1), (1, -1), (1, 1)],
    5: [(-1, -1), (-1, 1), (0, 0), (1, -1), (1, 1)],
    6: [(-1, -1), (-1, 0), (-1, 1), (1, -1), (1, 0), (1, 1)],
}


def mm_to_m(value_mm):
    """Lengths mm -> m (the one conversion into MuJoCo units)."""
    return np.asarray(value_mm, dtype=float) * _M_PER_MM


def m_to_mm(value_m):
    """Lengths m -> mm (the one conversion out of MuJoCo units)."""
    return np.asarray(value_m, dtype=float) / _M_PER_MM


def endoscope_fovy_deg(cfg: WorldConfig) -> float:
    """MuJoCo's vertical FOV from the nominal diagonal FOV and the aspect ratio, deg."""
    e = cfg.endoscope
    half_diag = math.tan(math.radians(e.fov_diag_deg) / 2.0)
    half_h = half_diag * e.height_px / math.hypot(e.width_px, e.height_px)
    return math.degrees(2.0 * math.atan(half_h))


def endoscope_intrinsics(cfg: WorldConfig) -> dict[str, float]:
    """Pinhole intrinsics of the endoscope, px (OpenCV convention: pixel centres at integers).

    Returns:
        ``{fx, fy, cx, cy, width, height, fovy_deg, fov_diag_deg}``.
    """
    e = cfg.endoscope
    fy = (e.height_px / 2.0) / math.tan(math.radians(endoscope_fovy_deg(cfg)) / 2.0)
    return {
        "fx": fy,
        "fy": fy,
        "cx": (e.width_px - 1) / 2.0,
        "cy": (e.height_px - 1) / 2.0,
        "width": float(e.width_px),
        "height": float(e.height_px),
        "fovy_deg": endoscope_fovy_deg(cfg),
        "fov_diag_deg": float(e.fov_diag_deg),
    }


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _mat_to_quat(rot: np.ndarray) -> np.ndarray:
    """(3, 3) rotation -> MuJoCo quaternion [w, x, y, z]."""
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).ravel())
    return quat


def _rot(euler_deg) -> np.ndarray:
    """Rx(a) Ry(b) Rz(g) from degrees (the kinematics' Euler convention)."""
    return euler_xyz_to_matrix(euler_deg)


def _placement(prev_row: np.ndarray | None, offset_deg: float) -> str:
    """pos/quat attributes of ``Tz(d) Tx(a) Rx(alpha) Rz(offset)`` (metres)."""
    t = np.eye(4)
    if prev_row is not None:
        a_mm, alpha_deg, d_mm, _ = prev_row
        t = dh_transform(a_mm, np.deg2rad(alpha_deg), d_mm, 0.0)
    rot = t[:3, :3] @ _rot([0.0, 0.0, offset_deg])
    return f'pos="{_fmt(mm_to_m(t[:3, 3]))}" quat="{_fmt(_mat_to_quat(rot))}"'


_LINK_RADIUS_MM = (42.0, 30.0, 26.0, 20.0, 18.0, 16.0)


def _link_geoms(row: np.ndarray, radius_mm: float, rgba: str) -> list[str]:
    """Capsules from the body origin along z by d, then along x by a."""
    a_mm, _, d_mm, _ = row
    p0, p1, p2 = np.zeros(3), np.array([0.0, 0.0, d_mm]), np.array([a_mm, 0.0, d_mm])
    geoms = [f'<geom type="sphere" size="{_fmt(mm_to_m(radius_mm * 1.05))}" rgba="{rgba}" group="{ARM_GEOM_GROUP}"/>']
    for start, end in ((p0, p1), (p1, p2)):
        if np.linalg.norm(end - start) > 1e-9:
            geoms.append(
                f'<geom type="capsule" size="{_fmt(mm_to_m(radius_mm))}" '
                f'fromto="{_fmt(mm_to_m(start))} {_fmt(mm_to_m(end))}" rgba="{rgba}" '
                f'group="{ARM_GEOM_GROUP}"/>'
            )
    return geoms


def _pip_mesh_asset(cfg: WorldConfig) -> str:
    """The pip mesh: a regular ``pip_segments``-gon prism, axis z, centred at the origin (m).

    Cheaper to draw than a MuJoCo cylinder (28 slices x 16 stacks). MuJoCo takes the
    convex hull of the vertices and moves the mesh frame to its inertial frame; a
    symmetric prism keeps its centre, and the geom frame absorbs the rotation.
    """
    d = cfg.die
    if d.pip_segments < 3:
        raise ConfigError(f"world.die.pip_segments must be >= 3, got {d.pip_segments}")
    angle = 2.0 * np.pi * np.arange(d.pip_segments) / d.pip_segments
    ring = np.column_stack([np.cos(angle), np.sin(angle)]) * d.pip_radius_mm
    half_h = max(d.pip_proud_mm, 0.05)
    vertices = np.concatenate([np.column_stack([ring, np.full(d.pip_segments, z)]) for z in (-half_h, half_h)])
    return f'<mesh name="{PIP_MESH}" vertex="{_fmt(mm_to_m(vertices))}"/>'


def _die_geoms(cfg: WorldConfig) -> list[str]:
    d = cfg.die
    half = d.size_mm / 2.0
    geoms = [
        f'<geom name="die_body" type="box" size="{_fmt(mm_to_m([half] * 3))}" rgba="{_fmt(d.rgba)}" material="die"/>'
    ]
    for normal, count in DIE_FACE_PIPS.items():
        n = np.array(normal, dtype=float)
        # Face axes u, v perpendicular to n.
        u = np.roll(np.abs(n), 1)
        v = np.cross(n, u)
        # Pip axis along n: rotation whose z column is n.
        rot = np.column_stack([u, v, n])
        quat = _mat_to_quat(rot)
        for k, (iu, iv) in enumerate(_PIP_LAYOUT[count]):
            centre = n * half + (iu * u + iv * v) * d.pip_spacing_mm
            geoms.append(
                f'<geom name="pip{count}_{k}" type="mesh" mesh="{PIP_MESH}" '
                f'pos="{_fmt(mm_to_m(centre))}" quat="{_fmt(quat)}" rgba="{_fmt(d.pip_rgba)}"/>'
            )
    return geoms


def _gripper_geoms(cfg: WorldConfig) -> list[str]:
    """Gripper housing, fingers and endoscope probe in the TCP frame (mm -> m)."""
    g = cfg.gripper
    rgba, frgba = _fmt(g.rgba), _fmt(g.finger_rgba)
    tool_a, tool_d = MECA500.dh[5, 0], MECA500.dh[5, 2]
    flange_d = MECA500_FLANGE.dh[5, 2]
    # TCP frame: the flange face lies at x = -tool_a, z = -(tool_d - flange_d).
    flange_z = -(tool_d - flange_d)
    housing_x = (-tool_a - 14.0, -tool_a + 14.0)
    housing_z = (flange_z, g.finger_gap_mm / 2.0 + g.finger_thickness_mm)
    centre = [(housing_x[0] + housing_x[1]) / 2, 0.0, (housing_z[0] + housing_z[1]) / 2]
    half = [(housing_x[1] - housing_x[0]) / 2, 16.0, (housing_z[1] - housing_z[0]) / 2]
    geoms = [
        f'<geom name="gripper_housing" type="box" size="{_fmt(mm_to_m(half))}" '
        f'pos="{_fmt(mm_to_m(centre))}" rgba="{rgba}"/>'
    ]
    top, bottom = housing_x[1], g.finger_below_tcp_mm
    for side, sign in (("a", 1.0), ("b", -1.0)):
        fpos = [(top + bottom) / 2, 0.0, sign * g.finger_gap_mm / 2.0]
        fhalf = [(bottom - top) / 2, g.finger_width_mm / 2.0, g.finger_thickness_mm / 2.0]
        geoms.append(
            f'<geom name="fingertip_{side}" type="box" size="{_fmt(mm_to_m(fhalf))}" '
            f'pos="{_fmt(mm_to_m(fpos))}" rgba="{frgba}"/>'
        )
    lens = np.asarray(cfg.endoscope.offset_tool_mm, dtype=float)
    probe_start = np.array([housing_x[1], lens[1], lens[2]])
    if lens[0] - 1.0 > probe_start[0]:
        geoms.append(
            f'<geom name="endoscope_probe" type="cylinder" size="{_fmt(mm_to_m(3.5))}" '
            f'fromto="{_fmt(mm_to_m(probe_start))} {_fmt(mm_to_m(lens - [1.0, 0, 0]))}" '
            f'rgba="0.1 0.1 0.1 1"/>'
        )
    return geoms


def _endoscope_orientation(cfg: WorldConfig) -> np.ndarray:
    """Camera frame in the TCP frame: looks along +x_tool, image right = +y_tool."""
    # MuJoCo cameras look along -z_cam, x_cam right, y_cam up.
    base = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
    return _rot([0.0, -cfg.endoscope.tilt_deg, 0.0]) @ base


def _look_at_quat(pos_mm, target_mm) -> np.ndarray:
    """Quaternion of a camera at pos looking at target with world z up."""
    pos, target = np.asarray(pos_mm, float), np.asarray(target_mm, float)
    back = pos - target
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return _mat_to_quat(np.column_stack([right, up, back]))


def _table_assets(cfg: WorldConfig) -> str:
    """Texture + material of the table; ``builtin: none`` gives a plain rgb1 table (faster)."""
    t = cfg.table
    if t.builtin == "none":
        return (
            f'<material name="{TABLE_MATERIAL}" rgba="{_fmt([*t.rgb1, 1.0])}" '
            f'texrepeat="{_fmt(t.texrepeat)}" reflectance="0"/>'
        )
    return (
        f'<texture name="table" type="2d" builtin="{t.builtin}" rgb1="{_fmt(t.rgb1)}" '
        f'rgb2="{_fmt(t.rgb2)}" width="{t.texture_px}" height="{t.texture_px}" mark="edge" '
        f'markrgb="0.5 0.5 0.5"/>'
        f'<material name="{TABLE_MATERIAL}" texture="table" texrepeat="{_fmt(t.texrepeat)}" '
        f'texuniform="true" reflectance="0"/>'
    )


def build_mjcf(cfg: WorldConfig, arm: ArmModel = MECA500) -> str:
    """The MJCF XML of the cell.

    Args:
        cfg: world config (camera, lights, table, die, gripper).
        arm: DH model; its last row places the TCP (tool) body.

    Returns:
        MJCF string (metres, radians in the compiled model).
    """
    e, t, led, sc, li = cfg.endoscope, cfg.table, cfg.led, cfg.scene_camera, cfg.lighting
    off_w = max(e.width_px, sc.width_px)
    off_h = max(e.height_px, sc.height_px)
    extent_m = 1.0
    body_open: list[str] = []
    body_close: list[str] = []
    colours = ("0.85 0.85 0.87 1", "0.82 0.82 0.84 1")
    for i in range(6):
        prev = None if i == 0 else arm.dh[i - 1]
        lo, hi = arm.joint_limits_deg[i]
        body_open.append(f'<body name="link{i + 1}" {_placement(prev, arm.dh[i, 3])}>')
        body_open.append(
            f'<joint name="j{i + 1}" type="hinge" axis="0 0 1" limited="true" range="{_fmt(np.deg2rad([lo, hi]))}"/>'
        )
        if i < 5:
            body_open.extend(_link_geoms(arm.dh[i], _LINK_RADIUS_MM[i], colours[i % 2]))
        else:
            flange_d = MECA500_FLANGE.dh[5, 2]
            body_open.extend(_link_geoms(MECA500_FLANGE.dh[5], _LINK_RADIUS_MM[5], colours[1]))
            body_open.append(
                f'<site name="{FLANGE_SITE}" pos="{_fmt(mm_to_m([0, 0, flange_d]))}" '
                f'quat="{_fmt(_mat_to_quat(_rot([arm.dh[5, 1], 0.0, 0.0])))}" size="0.002"/>'
            )
        body_close.append("</body>")
    cam_pos = mm_to_m(e.offset_tool_mm)
    cam_quat = _mat_to_quat(_endoscope_orientation(cfg))
    tool_body = [
        f'<body name="tool" pos="{_fmt(mm_to_m([arm.dh[5, 0], 0, arm.dh[5, 2]]))}" '
        f'quat="{_fmt(_mat_to_quat(_rot([arm.dh[5, 1], 0.0, 0.0])))}">',
        f'<site name="{TCP_SITE}" size="0.001" rgba="1 0 0 0"/>',
        *_gripper_geoms(cfg),
        f'<body name="endoscope_body" pos="{_fmt(cam_pos)}" quat="{_fmt(cam_quat)}">',
        f'<camera name="{ENDOSCOPE_CAMERA}" fovy="{endoscope_fovy_deg(cfg):.9g}"/>',
        f'<light name="{LED_LIGHT}" mode="fixed" directional="false" pos="0 0 0" dir="0 0 -1" '
        f'diffuse="{_fmt(led.diffuse)}" specular="0.2 0.2 0.2" cutoff="{led.cutoff_deg:.6g}" '
        f'exponent="{led.exponent:.6g}" attenuation="{_fmt(led.attenuation)}" castshadow="false"/>',
        "</body>",
        "</body>",
    ]
    half_table = mm_to_m([t.size_mm[0] / 2, t.size_mm[1] / 2, 5.0])
    xml = f"""
<mujoco model="servonet_meca500_cell">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="{cfg.substep_s:.9g}" gravity="0 0 0"/>
  <statistic extent="{extent_m}" center="0.2 0 0.1"/>
  <visual>
    <quality offsamples="0" shadowsize="0"/>
    <global offwidth="{off_w}" offheight="{off_h}"/>
    <map znear="{float(mm_to_m(e.znear_mm)) / extent_m:.9g}" zfar="5"/>
    <headlight ambient="{_fmt(li.headlight_ambient)}" diffuse="{_fmt(li.headlight_diffuse)}"
               specular="0 0 0"/>
  </visual>
  <asset>
    {_table_assets(cfg)}
    <material name="die" specular="0.3" shininess="0.3"/>
    {_pip_mesh_asset(cfg)}
  </asset>
  <worldbody>
    <light name="{AMBIENT_LIGHT}" directional="true" pos="0.2 0 1.5" dir="{_fmt(li.overhead_dir)}"
           diffuse="{_fmt(li.overhead_diffuse)}" specular="0 0 0" castshadow="false"/>
    <geom name="table" type="box" size="{_fmt(half_table)}"
          pos="{_fmt(mm_to_m([*t.centre_xy_mm, -5.0]))}" material="{TABLE_MATERIAL}"/>
    <geom name="base" type="cylinder" size="{_fmt(mm_to_m([55, 40]))}"
          pos="{_fmt(mm_to_m([0, 0, 40]))}" rgba="0.8 0.8 0.82 1" group="{ARM_GEOM_GROUP}"/>
    <camera name="{SCENE_CAMERA}" pos="{_fmt(mm_to_m(sc.pos_mm))}"
            quat="{_fmt(_look_at_quat(sc.pos_mm, sc.target_mm))}" fovy="{sc.fovy_deg:.6g}"/>
    <body name="{DIE_BODY}" mocap="true" pos="{_fmt(mm_to_m([255, 0, cfg.die.size_mm / 2]))}">
      {"".join(_die_geoms(cfg))}
    </body>
    {"".join(body_open)}
    {"".join(tool_body)}
    {"".join(body_close)}
  </worldbody>
</mujoco>
"""
    return xml
