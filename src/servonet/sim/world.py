"""SimWorld: the MuJoCo model and data of the cell, and its renderers.

The world is kinematic: joint angles are set (``set_joints``), MuJoCo computes
the frames (``mj_kinematics``), nothing is integrated here. Time and motion
belong to :class:`servonet.sim.clock.SimClock` and
:class:`servonet.sim.robot.SimRobot`. Rendering happens only on request.

All rendering runs on the world's :class:`servonet.sim.render.RenderThread`:
``render_*`` may be called from any thread (servo loop, twin MJPEG server, ...).

The world's variation (``cfg.randomize``) is drawn with :meth:`SimWorld.vary`
(:mod:`servonet.sim.variation`) and applied to the model by
:class:`servonet.sim.appearance.Appearance`; the camera's part (sensor, latency)
reaches :class:`servonet.sim.camera.SimCamera` through a variation hook.

Longer than 300 lines because it is the one facade over the model and data that
every simulated device shares (state, die, renders, variation); the parts behind it
are render.py, appearance.py and variation.py.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from servonet.errors import SimError
from servonet.kinematics import matrix_to_pose
from servonet.sim.appearance import Appearance
from servonet.sim.mjcf import (
    ARM_GEOM_GROUP,
    DIE_BODY,
    ENDOSCOPE_CAMERA,
    HIDDEN_Z_MM,
    SCENE_CAMERA,
    TCP_SITE,
    m_to_mm,
    mm_to_m,
)
from servonet.sim.model import build_mjcf, endoscope_intrinsics
from servonet.sim.render import RenderThread
from servonet.sim.variation import Variation, draw_variation
from servonet.sim.world_config import WorldConfig

__all__ = ["SimWorld", "WorldState"]


@dataclass(frozen=True)
class WorldState:
    """What moves in the world at one instant (for renders of an earlier time).

    Attributes:
        qpos: (6,) joint angles, rad.
        die_pos: (3,) die mocap position, m. die_quat: (4,) its orientation.
        qdot_deg_s: (6,) the arm's joint rates then, deg/s (``snapshot(rates=True)``; for exposure blur).
    """

    qpos: np.ndarray
    die_pos: np.ndarray
    die_quat: np.ndarray
    qdot_deg_s: np.ndarray | None = None


class SimWorld:
    """The simulated Meca500 cell.

    Args:
        cfg: world config (``conf/world/sim.yaml``).

    Attributes:
        model: ``mujoco.MjModel`` (metres, radians).
        data: ``mujoco.MjData``.
        lock: re-entrant lock guarding model/data (held by the clock while stepping).
    """

    def __init__(self, cfg: WorldConfig):
        self.cfg = cfg
        self.xml = build_mjcf(cfg)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.lock = threading.RLock()
        self._renders = RenderThread(self.model)
        # The arm is behind the endoscope, never in its view: not drawn there (same pixels).
        self._endoscope_option = mujoco.MjvOption()
        self._endoscope_option.geomgroup[ARM_GEOM_GROUP] = 0
        self._tcp_site = self.model.site(TCP_SITE).id
        self._die_mocap = int(self.model.body(DIE_BODY).mocapid[0])
        self._appearance = Appearance(self.model, cfg)  # fills the table textures before any render
        self._variation_hooks: list[Callable[[Variation], None]] = []
        self.variation_version = 0
        self._die_xy_yaw: tuple[float, float, float] | None = None  # as placed (without the drawn yaw)
        self._sync_hooks: list = []
        self._rate_source: Callable[[], np.ndarray] | None = None
        self.remove_die()
        self.set_joints(np.zeros(6))
        if cfg.randomize.enabled_factors():
            self.vary(cfg.randomize.seed)

    # ----------------------------------------------------------------- state
    def add_sync_hook(self, fn: Callable[[], None]) -> None:
        """Registers ``fn()`` to run before the world is read or rendered.

        The simulated robot evaluates its queued motion lazily; its hook brings
        the joints up to the current simulated time.
        """
        self._sync_hooks.append(fn)

    def remove_sync_hook(self, fn: Callable[[], None]) -> None:
        """Unregisters a sync hook (no-op when absent)."""
        if fn in self._sync_hooks:
            self._sync_hooks.remove(fn)

    def set_rate_source(self, fn: Callable[[], np.ndarray] | None) -> None:
        """Registers what reports the arm's joint rates (deg/s, (6,)): the simulated robot; None: at rest."""
        self._rate_source = fn

    def sync(self) -> None:
        """Runs the sync hooks (joints up to the current simulated time)."""
        with self.lock:
            for fn in self._sync_hooks:
                fn()

    def _update_frames(self) -> None:
        """Body, site, camera and light frames from qpos and mocap (no dynamics)."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def set_joints(self, q_deg: np.ndarray) -> None:
        """Sets the arm's joint angles (deg, (6,)) and updates the frames."""
        q = np.asarray(q_deg, dtype=float)
        if q.shape != (6,) or not np.all(np.isfinite(q)):
            raise SimError(f"set_joints needs 6 finite angles in deg, got {q_deg!r}")
        with self.lock:
            self.data.qpos[:6] = np.deg2rad(q)
            self._update_frames()

    def joints_deg(self) -> np.ndarray:
        """Current joint angles of the model, deg (6,)."""
        with self.lock:
            self.sync()
            return np.rad2deg(self.data.qpos[:6].copy())

    def tcp_matrix(self) -> np.ndarray:
        """(4, 4) TCP pose from MuJoCo's ``tcp`` site, translation in mm."""
        with self.lock:
            self.sync()
            t = np.eye(4)
            t[:3, :3] = self.data.site_xmat[self._tcp_site].reshape(3, 3)
            t[:3, 3] = m_to_mm(self.data.site_xpos[self._tcp_site])
        return t

    def tcp_pose(self) -> np.ndarray:
        """TCP pose ``[x, y, z (mm), alpha, beta, gamma (deg)]`` from MuJoCo."""
        return matrix_to_pose(self.tcp_matrix())

    def site_jacobian(self) -> np.ndarray:
        """MuJoCo's ``mj_jacSite`` of the TCP: rad/s -> [mm/s; rad/s], (6, 6)."""
        with self.lock:
            self.sync()
            jacp = np.zeros((3, self.model.nv))
            jacr = np.zeros((3, self.model.nv))
            mujoco.mj_comPos(self.model, self.data)  # joint axes (cdof) for the Jacobian
            mujoco.mj_jacSite(self.model, self.data, jacp, jacr, self._tcp_site)
        return np.vstack([m_to_mm(jacp[:, :6]), jacr[:, :6]])

    # ------------------------------------------------------------------- die
    def place_die(self, x_mm: float, y_mm: float, yaw_deg: float = 0.0) -> None:
        """Puts the die on the table, five up, centred at (x, y) mm, yawed about z (deg).

        A drawn die factor adds its yaw and sets the size; the first placement after
        a draw without an anchor lays the clutter out around the die.
        """
        vals = np.array([x_mm, y_mm, yaw_deg], dtype=float)
        if not np.all(np.isfinite(vals)):
            raise SimError(f"place_die needs finite x_mm, y_mm, yaw_deg, got {vals.tolist()}")
        quat = np.empty(4)
        yaw = np.deg2rad(yaw_deg + self._appearance.die_yaw_offset_deg())
        mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 0.0, 1.0]), yaw)
        with self.lock:
            if not self._appearance.clutter_anchored:
                self._appearance.anchor_clutter((float(x_mm), float(y_mm)))
            self.data.mocap_pos[self._die_mocap] = mm_to_m([x_mm, y_mm, self._appearance.die_half_mm()])
            self.data.mocap_quat[self._die_mocap] = quat
            self._update_frames()
            self._die_xy_yaw = (float(x_mm), float(y_mm), float(yaw_deg))

    def remove_die(self) -> None:
        """Takes the die out of the scene."""
        with self.lock:
            self.data.mocap_pos[self._die_mocap] = mm_to_m([0.0, 0.0, HIDDEN_Z_MM])
            self._update_frames()
            self._die_xy_yaw = None

    def die_xy_mm(self) -> np.ndarray | None:
        """Die centre (x, y) in mm, or None when absent."""
        return None if self._die_xy_yaw is None else np.array(self._die_xy_yaw[:2])

    def drawn_die_yaw_deg(self) -> float:
        """The yaw the drawn die factor adds to every placement, deg (0 in the nominal world)."""
        return float(self._appearance.die_yaw_offset_deg())

    def die_yaw_deg(self) -> float | None:
        """The die's yaw as it lies, deg: the placement's plus the drawn die factor's (None when absent)."""
        if self._die_xy_yaw is None:
            return None
        return float(self._die_xy_yaw[2] + self._appearance.die_yaw_offset_deg())

    def tcp_die_error_mm(self) -> float | None:
        """Horizontal distance TCP - die centre, mm (None without a die)."""
        die = self.die_xy_mm()
        if die is None:
            return None
        return float(np.linalg.norm(self.tcp_matrix()[:2, 3] - die))

    # ------------------------------------------------------------- rendering
    @property
    def intrinsics(self) -> dict[str, float]:
        """Endoscope intrinsics ``{fx, fy, cx, cy, width, height, fovy_deg, ...}`` in px."""
        return endoscope_intrinsics(self.cfg)

    def _render(
        self, camera: str, height: int, width: int, option: mujoco.MjvOption | None = None, sync: bool = True
    ) -> np.ndarray:
        """RGB uint8 view of a camera; ``option`` picks what is drawn (None: MuJoCo's defaults)."""
        self._renders.prepare(height, width)  # GL setup without the world lock: the clock keeps running
        with self.lock:
            if sync:
                self.sync()
            return self._renders.render(self.data, camera, height, width, option)

    def render_endoscope(self, state: WorldState | None = None) -> np.ndarray:
        """Endoscope view, RGB uint8 (H, W, 3) (480, 640, 3 by default).

        Drawn without the arm's links and base (``ARM_GEOM_GROUP``): they are behind
        the lens, so the pixels are the same, and the render is cheaper.

        Args:
            state: render the arm and die as they were in this snapshot (:meth:`snapshot`)
                instead of now; the world is left as it was.
        """
        e = self.cfg.endoscope
        if state is None:
            return self._render(ENDOSCOPE_CAMERA, e.height_px, e.width_px, self._endoscope_option)
        with self.lock:
            now = self.snapshot()
            self._set_state(state)
            try:
                return self._render(ENDOSCOPE_CAMERA, e.height_px, e.width_px, self._endoscope_option, sync=False)
            finally:
                self._set_state(now)

    def snapshot(self, rates: bool = False) -> WorldState:
        """The joints and the die now (after the sync hooks), for :meth:`render_endoscope`.

        Args:
            rates: also the arm's joint rates (from the rate source; zeros without one).
        """
        with self.lock:
            self.sync()
            qdot = None
            if rates:
                qdot = np.zeros(6) if self._rate_source is None else np.asarray(self._rate_source(), dtype=float)
            return WorldState(
                qpos=self.data.qpos[:6].copy(),
                die_pos=self.data.mocap_pos[self._die_mocap].copy(),
                die_quat=self.data.mocap_quat[self._die_mocap].copy(),
                qdot_deg_s=qdot,
            )

    def _set_state(self, state: WorldState) -> None:
        self.data.qpos[:6] = state.qpos
        self.data.mocap_pos[self._die_mocap] = state.die_pos
        self.data.mocap_quat[self._die_mocap] = state.die_quat
        self._update_frames()

    def render_scene(self) -> np.ndarray:
        """External scene-camera view, RGB uint8 (H, W, 3)."""
        s = self.cfg.scene_camera
        return self._render(SCENE_CAMERA, s.height_px, s.width_px)

    # ------------------------------------------------------------- variation
    @property
    def variation(self) -> Variation:
        """The world drawn last (``Variation(seed)`` with every factor None: nominal)."""
        return self._appearance.variation

    def add_variation_hook(self, fn: Callable[[Variation], None]) -> None:
        """Registers ``fn(variation)``, run (under the lock) each time a world is set (the camera's sensor)."""
        self._variation_hooks.append(fn)

    def remove_variation_hook(self, fn: Callable[[Variation], None]) -> None:
        """Unregisters a variation hook (no-op when absent)."""
        if fn in self._variation_hooks:
            self._variation_hooks.remove(fn)

    def set_variation(self, variation: Variation, anchor_xy_mm: tuple[float, float] | None = None) -> None:
        """Applies ``variation`` (every factor; None factors nominal) and tells the hooks.

        A die on the table is placed again (the drawn yaw and size). The clutter is laid
        out around ``anchor_xy_mm``, else around the die on the table, else around the
        die's next placement.
        """
        with self.lock:
            self.sync()
            die = self._die_xy_yaw
            if anchor_xy_mm is None and die is not None:
                anchor_xy_mm = die[:2]
            anchor = None if anchor_xy_mm is None else (float(anchor_xy_mm[0]), float(anchor_xy_mm[1]))
            self._appearance.apply(variation, anchor)
            if die is not None:
                self.place_die(*die)
            self._update_frames()
            self.variation_version += 1
            for fn in self._variation_hooks:
                fn(variation)

    def vary(self, seed: int, anchor_xy_mm: tuple[float, float] | None = None) -> dict:
        """Draws the world of ``seed`` from ``cfg.randomize`` and applies it (:meth:`set_variation`).

        Returns:
            The drawn values (``Variation.as_dict``, for meta.json and reports).
        """
        variation = draw_variation(self.cfg.randomize, seed, self.cfg.die.size_mm)
        self.set_variation(variation, anchor_xy_mm)
        return variation.as_dict()

    def reset_variation(self) -> None:
        """Back to the nominal world (the current seed kept for the camera's noise)."""
        self.set_variation(Variation(seed=self.variation.seed))

    def close(self) -> None:
        """Frees the renderers and the render thread; safe to call twice."""
        with self.lock:
            self._renders.close()
