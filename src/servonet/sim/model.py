"""MJCF of the simulated Meca500 cell, generated from the kinematics DH table.

One body per DH joint, one hinge about the body's z axis, so that MuJoCo's
``qpos`` (rad) is the Meca500 joint vector (deg) converted, and the ``tcp``
site's pose equals :func:`servonet.kinematics.forward_kinematics`.

Body ``link{i}`` carries the frame ``T_{i-1}^0 Rz(theta_i)``: its placement in
its parent is ``Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) Rz(offset_i)``. The
``tool`` body (child of ``link6``) is the TCP frame; the gripper, fingertips,
endoscope camera and its LED spotlight hang on it.

The element names, units and formatting are :mod:`servonet.sim.mjcf`'s, the
parts' geometry :mod:`servonet.sim.parts`'; this module assembles them and
holds the endoscope's optics (its MuJoCo FOV and pinhole intrinsics).
"""

from __future__ import annotations

import math

import numpy as np

from servonet.kinematics import MECA500, MECA500_FLANGE, ArmModel, euler_xyz_to_matrix
from servonet.sim.mjcf import (
    AMBIENT_LIGHT,
    ARM_GEOM_GROUP,
    DIE_BODY,
    ENDOSCOPE_BODY,
    ENDOSCOPE_CAMERA,
    FLANGE_SITE,
    LED_LIGHT,
    SCENE_CAMERA,
    TABLE_GEOM,
    TABLE_MATERIAL,
    TCP_SITE,
    floats,
    mat_to_quat,
    mm_to_m,
)
from servonet.sim.parts import (
    LINK_RADIUS_MM,
    clutter_geoms,
    die_geoms,
    endoscope_orientation,
    gripper_geoms,
    link_geoms,
    look_at_quat,
    pip_mesh_asset,
    placement,
    table_assets,
)
from servonet.sim.world_config import WorldConfig

__all__ = ["build_mjcf", "endoscope_fovy_deg", "endoscope_intrinsics"]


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
        body_open.append(f'<body name="link{i + 1}" {placement(prev, arm.dh[i, 3])}>')
        body_open.append(
            f'<joint name="j{i + 1}" type="hinge" axis="0 0 1" limited="true" range="{floats(np.deg2rad([lo, hi]))}"/>'
        )
        if i < 5:
            body_open.extend(link_geoms(arm.dh[i], LINK_RADIUS_MM[i], colours[i % 2]))
        else:
            flange_d = MECA500_FLANGE.dh[5, 2]
            body_open.extend(link_geoms(MECA500_FLANGE.dh[5], LINK_RADIUS_MM[5], colours[1]))
            body_open.append(
                f'<site name="{FLANGE_SITE}" pos="{floats(mm_to_m([0, 0, flange_d]))}" '
                f'quat="{floats(mat_to_quat(euler_xyz_to_matrix([arm.dh[5, 1], 0.0, 0.0])))}" size="0.002"/>'
            )
        body_close.append("</body>")
    cam_pos = mm_to_m(e.offset_tool_mm)
    cam_quat = mat_to_quat(endoscope_orientation(cfg))
    tool_body = [
        f'<body name="tool" pos="{floats(mm_to_m([arm.dh[5, 0], 0, arm.dh[5, 2]]))}" '
        f'quat="{floats(mat_to_quat(euler_xyz_to_matrix([arm.dh[5, 1], 0.0, 0.0])))}">',
        f'<site name="{TCP_SITE}" size="0.001" rgba="1 0 0 0"/>',
        *gripper_geoms(cfg),
        f'<body name="{ENDOSCOPE_BODY}" pos="{floats(cam_pos)}" quat="{floats(cam_quat)}">',
        f'<camera name="{ENDOSCOPE_CAMERA}" fovy="{endoscope_fovy_deg(cfg):.9g}"/>',
        f'<light name="{LED_LIGHT}" mode="fixed" directional="false" pos="0 0 0" dir="0 0 -1" '
        f'diffuse="{floats(led.diffuse)}" specular="0.2 0.2 0.2" cutoff="{led.cutoff_deg:.6g}" '
        f'exponent="{led.exponent:.6g}" attenuation="{floats(led.attenuation)}" castshadow="false"/>',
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
    <headlight ambient="{floats(li.headlight_ambient)}" diffuse="{floats(li.headlight_diffuse)}"
               specular="0 0 0"/>
  </visual>
  <asset>
    {table_assets(cfg)}
    <material name="die" specular="0.3" shininess="0.3"/>
    {pip_mesh_asset(cfg)}
  </asset>
  <worldbody>
    <light name="{AMBIENT_LIGHT}" directional="true" pos="0.2 0 1.5" dir="{floats(li.overhead_dir)}"
           diffuse="{floats(li.overhead_diffuse)}" specular="0 0 0" castshadow="false"/>
    <geom name="{TABLE_GEOM}" type="box" size="{floats(half_table)}"
          pos="{floats(mm_to_m([*t.centre_xy_mm, -5.0]))}" material="{TABLE_MATERIAL}"/>
    {clutter_geoms(cfg)}
    <geom name="base" type="cylinder" size="{floats(mm_to_m([55, 40]))}"
          pos="{floats(mm_to_m([0, 0, 40]))}" rgba="0.8 0.8 0.82 1" group="{ARM_GEOM_GROUP}"/>
    <camera name="{SCENE_CAMERA}" pos="{floats(mm_to_m(sc.pos_mm))}"
            quat="{floats(look_at_quat(sc.pos_mm, sc.target_mm))}" fovy="{sc.fovy_deg:.6g}"/>
    <body name="{DIE_BODY}" mocap="true" pos="{floats(mm_to_m([255, 0, cfg.die.size_mm / 2]))}">
      {"".join(die_geoms(cfg))}
    </body>
    {"".join(body_open)}
    {"".join(tool_body)}
    {"".join(body_close)}
  </worldbody>
</mujoco>
"""
    return xml
