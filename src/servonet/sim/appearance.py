"""Applies the world part of a :class:`~servonet.sim.variation.Variation` to the MuJoCo model.

Every factor is set from the nominal values recorded when the world was built,
so draws never accumulate and ``Variation(seed)`` (all factors None) restores
the nominal world exactly. Fields touched per factor:

* die: box half-size, pip positions, body and pip colours (and, through
  :meth:`Appearance.die_half_mm` / :meth:`Appearance.die_yaw_offset_deg`, the
  die's height and yaw when :class:`~servonet.sim.world.SimWorld` places it);
* light: overhead light colour and direction, headlight, LED colour, spot
  exponent and distance attenuation;
* table: the table geom's material (one of the procedural textures), its
  tint, and the table's position and rotation (the texture slides and turns);
* mount: the endoscope body's position and orientation in the tool frame (the
  camera and its LEDs; the kinematics, and so the controller, never see it);
* clutter: the distractor geoms' shape, size, colour and pose around an anchor.

The caller holds the world lock and updates the frames afterwards.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from servonet.sim.mjcf import (
    AMBIENT_LIGHT,
    CLUTTER_SLOTS,
    DIE_BODY,
    ENDOSCOPE_BODY,
    HIDDEN_Z_MM,
    LED_LIGHT,
    TABLE_GEOM,
    mm_to_m,
)
from servonet.sim.parts import clutter_geom_name, pip_centres_mm, table_variant_name
from servonet.sim.textures import table_texture
from servonet.sim.variation import ClutterObject, Variation, factor_rng
from servonet.sim.world_config import WorldConfig

__all__ = ["Appearance"]

_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
}


def _axis_quat(axis: ArrayLike, angle_rad: float) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, dtype=float), float(angle_rad))
    return quat


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _tilted(direction: np.ndarray, tilt_deg: float, azimuth_deg: float) -> np.ndarray:
    """``direction`` turned by ``tilt_deg`` towards ``azimuth_deg`` around it (unit vector)."""
    d = direction / np.linalg.norm(direction)
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    t, a = math.radians(tilt_deg), math.radians(azimuth_deg)
    return math.cos(t) * d + math.sin(t) * (math.cos(a) * e1 + math.sin(a) * e2)


class Appearance:
    """The variable part of the model, with its nominal values.

    Args:
        model: the compiled ``mujoco.MjModel`` (its table textures are filled here,
            before any renderer uploads them).
        cfg: the world config it was built from.
    """

    def __init__(self, model: mujoco.MjModel, cfg: WorldConfig):
        self.model = model
        self.cfg = cfg
        m = model
        self._die_geoms = np.flatnonzero(m.geom_bodyid == m.body(DIE_BODY).id)  # box, then the pips in build order
        self._led, self._ambient = m.light(LED_LIGHT).id, m.light(AMBIENT_LIGHT).id
        self._table = m.geom(TABLE_GEOM).id
        self._endoscope = m.body(ENDOSCOPE_BODY).id
        self._variants = (
            [m.material(table_variant_name(i)).id for i in range(cfg.randomize.table.textures)]
            if cfg.randomize.table.enabled
            else []
        )
        self._clutter = (
            [m.geom(clutter_geom_name(i)).id for i in range(CLUTTER_SLOTS)] if cfg.randomize.clutter.enabled else []
        )
        self._nominal = {
            "geom_size": m.geom_size[self._die_geoms].copy(),
            "geom_pos": m.geom_pos[self._die_geoms].copy(),
            "die_rgba": m.geom_rgba[self._die_geoms].copy(),
            "light_diffuse": m.light_diffuse.copy(),
            "light_dir": m.light_dir.copy(),
            "light_exponent": m.light_exponent.copy(),
            "light_attenuation": m.light_attenuation.copy(),
            "headlight": (m.vis.headlight.ambient.copy(), m.vis.headlight.diffuse.copy()),
            "table": (int(m.geom_matid[self._table]), m.geom_pos[self._table].copy(), m.geom_quat[self._table].copy()),
            "endoscope": (m.body_pos[self._endoscope].copy(), m.body_quat[self._endoscope].copy()),
        }
        self._fill_table_textures()
        self.variation = Variation(seed=int(cfg.randomize.seed))
        self._clutter_anchor: tuple[float, float] | None = None

    # ---------------------------------------------------------------- build
    def _fill_table_textures(self) -> None:
        """Writes the procedural textures into the model (drawn from ``randomize.seed``)."""
        t = self.cfg.randomize.table
        rng = factor_rng(self.cfg.randomize.seed, "table-textures")
        m = self.model
        for i, mat in enumerate(self._variants):
            tex = int(m.mat_texid[mat, mujoco.mjtTextureRole.mjTEXROLE_RGB])
            image = table_texture(
                t.patterns[i % len(t.patterns)],
                t.texture_px,
                t.texture_mm,
                float(rng.uniform(t.specks_per_dm2[0], t.specks_per_dm2[1])),
                float(rng.uniform(t.scratches_per_dm2[0], t.scratches_per_dm2[1])),
                rng,
            )
            adr = int(m.tex_adr[tex])
            m.tex_data[adr : adr + image.size] = image.reshape(-1)

    # ------------------------------------------------------------------ die
    def die_half_mm(self) -> float:
        """Half the die's edge in this world, mm."""
        scale = self.variation.die.size_scale if self.variation.die is not None else 1.0
        return self.cfg.die.size_mm / 2.0 * scale

    def die_yaw_offset_deg(self) -> float:
        """The yaw this world adds to every die placement, deg."""
        return self.variation.die.yaw_deg if self.variation.die is not None else 0.0

    def _apply_die(self) -> None:
        m, n, d = self.model, self._nominal, self.variation.die
        m.geom_size[self._die_geoms] = n["geom_size"]
        m.geom_pos[self._die_geoms] = n["geom_pos"]
        m.geom_rgba[self._die_geoms] = n["die_rgba"]
        if d is None:
            return
        box, pips = self._die_geoms[0], self._die_geoms[1:]
        m.geom_size[box] = n["geom_size"][0] * d.size_scale
        centres = pip_centres_mm(self.cfg.die.size_mm * d.size_scale, self.cfg.die.pip_spacing_mm * d.pip_spacing_scale)
        m.geom_pos[pips] = mm_to_m([c for _, _, c in centres])
        m.geom_rgba[box, :3] = np.clip(n["die_rgba"][0, :3] * np.asarray(d.tint), 0.0, 1.0)
        m.geom_rgba[pips, :3] = d.pip_grey

    # ---------------------------------------------------------------- light
    def _apply_light(self) -> None:
        m, n, li = self.model, self._nominal, self.variation.light
        m.light_diffuse[:] = n["light_diffuse"]
        m.light_dir[:] = n["light_dir"]
        m.light_exponent[:] = n["light_exponent"]
        m.light_attenuation[:] = n["light_attenuation"]
        m.vis.headlight.ambient[:], m.vis.headlight.diffuse[:] = n["headlight"]
        if li is None:
            return
        room = li.intensity * np.asarray(li.colour)
        m.light_diffuse[self._ambient] = n["light_diffuse"][self._ambient] * room
        m.light_dir[self._ambient] = _tilted(
            n["light_dir"][self._ambient], li.direction_tilt_deg, li.direction_azimuth_deg
        )
        m.vis.headlight.ambient[:] = n["headlight"][0] * room
        m.vis.headlight.diffuse[:] = n["headlight"][1] * room
        m.light_diffuse[self._led] = n["light_diffuse"][self._led] * li.led_intensity * np.asarray(li.colour)
        m.light_exponent[self._led] = li.led_exponent
        m.light_attenuation[self._led] = [1.0, 0.0, li.led_attenuation_quadratic]

    # ---------------------------------------------------------------- table
    def _apply_table(self) -> None:
        m, t = self.model, self.variation.table
        matid, pos, quat = self._nominal["table"]
        m.geom_matid[self._table], m.geom_pos[self._table], m.geom_quat[self._table] = matid, pos, quat
        if t is None:
            return
        mat = self._variants[t.texture]
        m.geom_matid[self._table] = mat
        m.mat_rgba[mat] = [*t.rgb, 1.0]
        m.geom_pos[self._table] = pos + mm_to_m([*t.shift_mm, 0.0])
        m.geom_quat[self._table] = _axis_quat([0.0, 0.0, 1.0], math.radians(t.rotation_deg))

    # ---------------------------------------------------------------- mount
    def _apply_mount(self) -> None:
        m, mt = self.model, self.variation.mount
        pos, quat = self._nominal["endoscope"]
        m.body_pos[self._endoscope], m.body_quat[self._endoscope] = pos, quat
        if mt is None:
            return
        m.body_pos[self._endoscope] = pos + mm_to_m(mt.offset_mm)  # tool frame (the body's parent)
        a = math.radians(mt.tilt_axis_deg)
        axis_cam = [math.cos(a), math.sin(a), 0.0]  # in the image plane of the camera
        m.body_quat[self._endoscope] = _quat_mul(quat, _axis_quat(axis_cam, math.radians(mt.tilt_deg)))

    # -------------------------------------------------------------- clutter
    def _clutter_objects(self) -> tuple[ClutterObject, ...]:
        return self.variation.clutter.objects if self.variation.clutter is not None else ()

    def anchor_clutter(self, anchor_xy_mm: tuple[float, float] | None) -> None:
        """Lays the distractors out around ``anchor_xy_mm`` (None: hidden until anchored)."""
        self._clutter_anchor = anchor_xy_mm
        objects = self._clutter_objects()
        m = self.model
        for k, geom in enumerate(self._clutter):
            if anchor_xy_mm is None or k >= len(objects):
                m.geom_pos[geom] = mm_to_m([0.0, 0.0, HIDDEN_Z_MM])
                continue
            o = objects[k]
            r, h = o.radius_mm, o.height_mm
            yaw = _axis_quat([0.0, 0.0, 1.0], math.radians(o.yaw_deg))
            if o.shape == "box":
                a = r / math.sqrt(1.0 + o.aspect**2)
                size, z, quat = [a, a * o.aspect, h / 2.0], h / 2.0, yaw
            elif o.shape == "cylinder":
                size, z, quat = [r, h / 2.0, 0.0], h / 2.0, yaw
            elif o.shape == "capsule":  # lying on the table, like a pen or a cable
                rho = min(h / 2.0, r / 2.0)
                size, z = [rho, r - rho, 0.0], rho
                quat = _quat_mul(yaw, _axis_quat([0.0, 1.0, 0.0], math.pi / 2.0))
            else:
                rho = min(h / 2.0, r)
                size, z, quat = [rho, 0.0, 0.0], rho, yaw
            m.geom_type[geom] = _GEOM_TYPES[o.shape]
            m.geom_size[geom] = mm_to_m(size)
            m.geom_pos[geom] = mm_to_m([anchor_xy_mm[0] + o.offset_mm[0], anchor_xy_mm[1] + o.offset_mm[1], z])
            m.geom_quat[geom] = quat
            m.geom_rgba[geom] = [*o.rgb, 1.0]

    @property
    def clutter_anchored(self) -> bool:
        """Whether the distractors have been laid out since the last draw."""
        return self._clutter_anchor is not None

    # ---------------------------------------------------------------- apply
    def apply(self, variation: Variation, anchor_xy_mm: tuple[float, float] | None = None) -> None:
        """Sets every factor of ``variation`` (None factors: nominal); clutter around ``anchor_xy_mm``."""
        self.variation = variation
        self._apply_die()
        self._apply_light()
        self._apply_table()
        self._apply_mount()
        self.anchor_clutter(anchor_xy_mm)
