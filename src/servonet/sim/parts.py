"""The parts of the simulated cell as MJCF elements: arm links, die, gripper, table, cameras.

Lengths in the config are mm; every element is written in metres through
:func:`~servonet.sim.mjcf.mm_to_m`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from servonet.errors import ConfigError
from servonet.kinematics import MECA500, MECA500_FLANGE, dh_transform, euler_xyz_to_matrix
from servonet.sim.mjcf import (
    ARM_GEOM_GROUP,
    CLUTTER_SLOTS,
    HIDDEN_Z_MM,
    PIP_MESH,
    TABLE_MATERIAL,
    floats,
    mat_to_quat,
    mm_to_m,
)
from servonet.sim.world_config import WorldConfig

__all__ = [
    "DIE_FACE_PIPS",
    "LINK_RADIUS_MM",
    "PIP_LAYOUT",
    "clutter_geom_name",
    "clutter_geoms",
    "die_geoms",
    "endoscope_orientation",
    "gripper_geoms",
    "link_geoms",
    "look_at_quat",
    "pip_centres_mm",
    "pip_mesh_asset",
    "placement",
    "table_assets",
    "table_variant_name",
]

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
PIP_LAYOUT: dict[int, list[tuple[int, int]]] = {
    1: [(0, 0)],
    2: [(-1, -1), (1, 1)],
    3: [(-1, -1), (0, 0), (1, 1)],
    4: [(-1, -1), (-1, 1), (1, -1), (1, 1)],
    5: [(-1, -1), (-1, 1), (0, 0), (1, -1), (1, 1)],
    6: [(-1, -1), (-1, 0), (-1, 1), (1, -1), (1, 0), (1, 1)],
}


def placement(prev_row: np.ndarray | None, offset_deg: float) -> str:
    """pos/quat attributes of ``Tz(d) Tx(a) Rx(alpha) Rz(offset)`` (metres)."""
    t = np.eye(4)
    if prev_row is not None:
        a_mm, alpha_deg, d_mm, _ = prev_row
        t = dh_transform(a_mm, np.deg2rad(alpha_deg), d_mm, 0.0)
    rot = t[:3, :3] @ euler_xyz_to_matrix([0.0, 0.0, offset_deg])
    return f'pos="{floats(mm_to_m(t[:3, 3]))}" quat="{floats(mat_to_quat(rot))}"'


LINK_RADIUS_MM = (42.0, 30.0, 26.0, 20.0, 18.0, 16.0)


def link_geoms(row: np.ndarray, radius_mm: float, rgba: str) -> list[str]:
    """Capsules from the body origin along z by d, then along x by a."""
    a_mm, _, d_mm, _ = row
    p0, p1, p2 = np.zeros(3), np.array([0.0, 0.0, d_mm]), np.array([a_mm, 0.0, d_mm])
    geoms = [f'<geom type="sphere" size="{floats(mm_to_m(radius_mm * 1.05))}" rgba="{rgba}" group="{ARM_GEOM_GROUP}"/>']
    for start, end in ((p0, p1), (p1, p2)):
        if np.linalg.norm(end - start) > 1e-9:
            geoms.append(
                f'<geom type="capsule" size="{floats(mm_to_m(radius_mm))}" '
                f'fromto="{floats(mm_to_m(start))} {floats(mm_to_m(end))}" rgba="{rgba}" '
                f'group="{ARM_GEOM_GROUP}"/>'
            )
    return geoms


def pip_mesh_asset(cfg: WorldConfig) -> str:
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
    return f'<mesh name="{PIP_MESH}" vertex="{floats(mm_to_m(vertices))}"/>'


def pip_centres_mm(size_mm: float, spacing_mm: float) -> list[tuple[tuple[int, int, int], int, np.ndarray]]:
    """Every pip of the die: ``(face normal, pips on that face, centre in the die frame (3,) mm)``.

    The pip's axis is the face normal; ``u, v`` (the face axes) follow :func:`_face_axes`.
    """
    half = size_mm / 2.0
    out = []
    for normal, count in DIE_FACE_PIPS.items():
        n = np.array(normal, dtype=float)
        u, v = _face_axes(n)
        for iu, iv in PIP_LAYOUT[count]:
            out.append((normal, count, n * half + (iu * u + iv * v) * spacing_mm))
    return out


def _face_axes(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Face axes u, v perpendicular to the face normal ``n``."""
    u = np.roll(np.abs(n), 1)
    return u, np.cross(n, u)


def die_geoms(cfg: WorldConfig) -> list[str]:
    """MJCF ``<geom>`` elements of the die: its body and a pip mesh per pip on each face."""
    d = cfg.die
    half = d.size_mm / 2.0
    body_size_m = floats(mm_to_m([half] * 3))
    geoms = [f'<geom name="die_body" type="box" size="{body_size_m}" rgba="{floats(d.rgba)}" material="die"/>']
    seen: dict[int, int] = {}
    for normal, count, centre in pip_centres_mm(d.size_mm, d.pip_spacing_mm):
        n = np.array(normal, dtype=float)
        quat = mat_to_quat(np.column_stack([*_face_axes(n), n]))  # pip axis (z) along n
        k = seen[count] = seen.get(count, -1) + 1
        geoms.append(
            f'<geom name="pip{count}_{k}" type="mesh" mesh="{PIP_MESH}" '
            f'pos="{floats(mm_to_m(centre))}" quat="{floats(quat)}" rgba="{floats(d.pip_rgba)}"/>'
        )
    return geoms


def gripper_geoms(cfg: WorldConfig) -> list[str]:
    """Gripper housing, fingers and endoscope probe in the TCP frame (mm -> m)."""
    g = cfg.gripper
    rgba, frgba = floats(g.rgba), floats(g.finger_rgba)
    tool_a, tool_d = MECA500.dh[5, 0], MECA500.dh[5, 2]
    flange_d = MECA500_FLANGE.dh[5, 2]
    # TCP frame: the flange face lies at x = -tool_a, z = -(tool_d - flange_d).
    flange_z = -(tool_d - flange_d)
    housing_x = (-tool_a - 14.0, -tool_a + 14.0)
    housing_z = (flange_z, g.finger_gap_mm / 2.0 + g.finger_thickness_mm)
    centre = [(housing_x[0] + housing_x[1]) / 2, 0.0, (housing_z[0] + housing_z[1]) / 2]
    half = [(housing_x[1] - housing_x[0]) / 2, 16.0, (housing_z[1] - housing_z[0]) / 2]
    geoms = [
        f'<geom name="gripper_housing" type="box" size="{floats(mm_to_m(half))}" '
        f'pos="{floats(mm_to_m(centre))}" rgba="{rgba}"/>'
    ]
    top, bottom = housing_x[1], g.finger_below_tcp_mm
    for side, sign in (("a", 1.0), ("b", -1.0)):
        fpos = [(top + bottom) / 2, 0.0, sign * g.finger_gap_mm / 2.0]
        fhalf = [(bottom - top) / 2, g.finger_width_mm / 2.0, g.finger_thickness_mm / 2.0]
        geoms.append(
            f'<geom name="fingertip_{side}" type="box" size="{floats(mm_to_m(fhalf))}" '
            f'pos="{floats(mm_to_m(fpos))}" rgba="{frgba}"/>'
        )
    lens = np.asarray(cfg.endoscope.offset_tool_mm, dtype=float)
    probe_start = np.array([housing_x[1], lens[1], lens[2]])
    if lens[0] - 1.0 > probe_start[0]:
        geoms.append(
            f'<geom name="endoscope_probe" type="cylinder" size="{floats(mm_to_m(3.5))}" '
            f'fromto="{floats(mm_to_m(probe_start))} {floats(mm_to_m(lens - [1.0, 0, 0]))}" '
            f'rgba="0.1 0.1 0.1 1"/>'
        )
    return geoms


def endoscope_orientation(cfg: WorldConfig) -> np.ndarray:
    """Camera frame in the TCP frame: looks along +x_tool, image right = +y_tool."""
    # MuJoCo cameras look along -z_cam, x_cam right, y_cam up.
    base = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
    return euler_xyz_to_matrix([0.0, -cfg.endoscope.tilt_deg, 0.0]) @ base


def look_at_quat(pos_mm: ArrayLike, target_mm: ArrayLike) -> np.ndarray:
    """Quaternion of a camera at pos looking at target with world z up."""
    pos, target = np.asarray(pos_mm, float), np.asarray(target_mm, float)
    back = pos - target
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return mat_to_quat(np.column_stack([right, up, back]))


def table_variant_name(i: int) -> str:
    """Texture and material name of the ``i``-th varied table texture."""
    return f"table_v{i}"


def clutter_geom_name(i: int) -> str:
    """Name of the ``i``-th distractor geom."""
    return f"clutter{i}"


def table_assets(cfg: WorldConfig) -> str:
    """Texture + material of the table; ``builtin: none`` gives a plain rgb1 table (faster).

    With the table factor on, also ``randomize.table.textures`` blank textures and their
    materials (filled by :class:`servonet.sim.appearance.Appearance` before the first render).
    """
    t = cfg.table
    if t.builtin == "none":
        assets = (
            f'<material name="{TABLE_MATERIAL}" rgba="{floats([*t.rgb1, 1.0])}" '
            f'texrepeat="{floats(t.texrepeat)}" reflectance="0"/>'
        )
    else:
        assets = (
            f'<texture name="table" type="2d" builtin="{t.builtin}" rgb1="{floats(t.rgb1)}" '
            f'rgb2="{floats(t.rgb2)}" width="{t.texture_px}" height="{t.texture_px}" mark="edge" '
            f'markrgb="0.5 0.5 0.5"/>'
            f'<material name="{TABLE_MATERIAL}" texture="table" texrepeat="{floats(t.texrepeat)}" '
            f'texuniform="true" reflectance="0"/>'
        )
    v = cfg.randomize.table
    if v.enabled:
        repeat = 1000.0 / v.texture_mm  # texuniform: repeats per metre
        for i in range(v.textures):
            name = table_variant_name(i)
            assets += (
                f'<texture name="{name}" type="2d" builtin="flat" rgb1="1 1 1" '
                f'width="{v.texture_px}" height="{v.texture_px}"/>'
                f'<material name="{name}" texture="{name}" texrepeat="{repeat:.9g} {repeat:.9g}" '
                f'texuniform="true" reflectance="0"/>'
            )
    return assets


def clutter_geoms(cfg: WorldConfig) -> str:
    """Distractor slots (hidden below the table until a draw places them), with the clutter factor on."""
    if not cfg.randomize.clutter.enabled:
        return ""
    return "".join(
        f'<geom name="{clutter_geom_name(i)}" type="box" size="0.005 0.005 0.005" '
        f'pos="0 0 {floats(mm_to_m(HIDDEN_Z_MM))}" rgba="0.5 0.5 0.5 1"/>'
        for i in range(CLUTTER_SLOTS)
    )
