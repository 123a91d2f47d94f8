"""SimRobot: a kinematic Meca500 implementing :class:`servonet.devices.Robot`.

The command surface of the simulated arm; its state and the integration on the
simulated clock are :class:`~servonet.sim.integration.ArmIntegrator`'s:

* ``move_pose``: joint interpolation on a synchronized trapezoid within the
  (scaled) Table 3.1 speeds and the configured joint accelerations;
* ``move_lin``: straight TCP line at SetCartLinVel with a trapezoidal speed
  profile, IK seeded with the previous joints;
* ``move_joints_vel``: acceleration-limited joint velocities, halted before the
  joint ranges, stopped by SetVelTimeout.

Joint ranges are the arm model's (the Meca500's own, ``servonet.kinematics.MECA500``);
:meth:`SimRobot.set_joint_limits` may only narrow them, as ``SetJointLimits``
on the real controller, and the initial joints must lie inside them.

Errors carry Meca500 codes (``RobotError.code``): 1016 pose out of reach,
1007 joint over limit. In error the arm holds still and refuses motion until
:meth:`reset_error`. Extra state for the protocol twin: :meth:`status`,
:meth:`pause_motion`, :meth:`resume_motion`,
:meth:`deactivate`, :meth:`reset_error`, :meth:`target_joints_deg`,
:meth:`move_joints`.

Longer than 300 lines because it is the whole Meca500 command surface the
protocol twin drives (settings and joint ranges, queued and velocity motion,
pause/resume, errors, reads, status); the arm's state and its integration
on the clock are already :mod:`servonet.sim.integration`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from servonet.devices import SETTING_RANGES
from servonet.errors import ConfigError, JointLimitError, RobotError, UnreachableError
from servonet.kinematics import (
    MECA500,
    ArmModel,
    forward_kinematics,
    inverse_kinematics,
    matrix_to_pose,
    tcp_velocity,
    within_joint_limits,
)
from servonet.meca500_codes import Code
from servonet.sim.clock import SimClock
from servonet.sim.config import SimRobotConfig
from servonet.sim.integration import MOVE_JOINTS, MOVE_LIN, MOVE_POSE, ArmIntegrator, QueuedMove
from servonet.sim.world import SimWorld

__all__ = ["RobotStatus", "SimRobot"]
_IDLE_EPS_DEG_S = 1e-9


def _check_setting(command: str, value: float, unit: str) -> None:
    """RobotError unless ``value`` lies in the range the Meca500 accepts for ``command``."""
    lo, hi = SETTING_RANGES[command]
    if not lo <= float(value) <= hi:
        raise RobotError(f"{command}({value}) outside {lo:g}-{hi:g} {unit}")


@dataclass(frozen=True)
class RobotStatus:
    """Meca500-like status flags (what ``[2007]`` reports)."""

    activated: bool
    homed: bool
    error_code: int | None
    paused: bool
    idle: bool


class SimRobot(ArmIntegrator):
    """Kinematic Meca500 (Meca500 units: deg, mm, deg/s, mm/s).

    Args:
        cfg: ``conf/robot/sim.yaml``.
        world: the world whose joints it drives.
        clock: the simulated clock; the robot attaches itself to it.
        arm: arm model (DH and the Meca500's own ranges; :meth:`set_joint_limits` may narrow them).

    Raises:
        ConfigError: an initial joint angle lies outside its range.
    """

    def __init__(self, cfg: SimRobotConfig, world: SimWorld, clock: SimClock, arm: ArmModel = MECA500):
        q0 = np.asarray(cfg.initial_joints_deg, float)
        lim = arm.joint_limits_deg
        for j in np.flatnonzero((q0 < lim[:, 0]) | (q0 > lim[:, 1])):
            raise ConfigError(
                f"robot.initial_joints_deg[{j}]={q0[j]:g} (J{j + 1}) is outside its range "
                f"[{lim[j, 0]:g}, {lim[j, 1]:g}] deg; start the arm inside the Meca500's ranges"
            )
        super().__init__(cfg, world, clock, arm)
        self.model_arm = arm
        self._rng = np.random.default_rng(cfg.seed)
        self.set_vel_timeout(cfg.vel_timeout_s)
        self.set_joint_vel_limit(cfg.joint_vel_limit_percent)
        self.set_cart_lin_vel(cfg.cart_lin_vel_mm_s)
        world.set_joints(self._q)
        world.add_sync_hook(self._sync)
        world.set_rate_source(self.joint_vel_deg_s)  # the camera's exposure blur
        clock.attach(self)

    # ------------------------------------------------------------- settings
    def activate_and_home(self) -> None:
        """Activates and homes (home = all joints 0 deg; no-op when already homed)."""
        with self._lock:
            self._activated = True
            if not self._homed:
                self._q = np.zeros(6)
                self._qdot = np.zeros(6)
                self._homed = True
                self.world.set_joints(self._q)
            self._vel_timeout_s = self.cfg.vel_timeout_s  # restored at activation

    def deactivate(self) -> None:
        """Stops and deactivates (homing is kept, as the sim has no brakes to lose)."""
        self.stop()
        with self._lock:
            self._activated = False

    def set_vel_timeout(self, timeout_s: float) -> None:
        """SetVelTimeout, s; valid 0.001-1 s."""
        _check_setting("SetVelTimeout", timeout_s, "s")
        self._vel_timeout_s = float(timeout_s)

    def set_joint_vel_limit(self, percent: float) -> None:
        """SetJointVelLimit: scales the Table 3.1 joint speeds, % in (0, 100]."""
        _check_setting("SetJointVelLimit", percent, "%")
        self._speed = self.arm.joint_speed_limits_deg_s * float(percent) / 100.0

    def set_cart_lin_vel(self, speed_mm_s: float) -> None:
        """SetCartLinVel, mm/s in (0, 1000]; used by moves queued afterwards."""
        _check_setting("SetCartLinVel", speed_mm_s, "mm/s")
        self._cart_lin_vel = float(speed_mm_s)

    def set_joint_limits(self, limits_deg: np.ndarray) -> None:
        """User joint ranges (SetJointLimits): (6, 2) ``[min, max]`` deg, each inside the model's own range.

        Raises:
            RobotError: a range is wider than the arm's own (the controller only narrows) or empty.
        """
        lim = self.check_joint_limits(limits_deg)
        with self._lock:
            self.arm = replace(self.model_arm, joint_limits_deg=lim)

    def check_joint_limits(self, limits_deg: np.ndarray) -> np.ndarray:
        """The ranges as a (6, 2) array, deg, if :meth:`set_joint_limits` would accept them.

        Raises:
            RobotError: a range is wider than the arm's own or empty.
        """
        lim = np.array(limits_deg, dtype=float)
        own = self.model_arm.joint_limits_deg
        if lim.shape != (6, 2) or not np.all(np.isfinite(lim)):
            raise RobotError(f"joint limits must be 6 finite [min, max] pairs in deg, got {limits_deg!r}")
        for j in range(6):
            lo, hi = lim[j]
            if not own[j, 0] <= lo < hi <= own[j, 1]:
                raise RobotError(
                    f"joint limits of J{j + 1} [{lo:g}, {hi:g}] deg must be a non-empty range inside its own "
                    f"[{own[j, 0]:g}, {own[j, 1]:g}] deg: SetJointLimits can only narrow the ranges"
                )
        return lim

    @property
    def joint_limits_deg(self) -> np.ndarray:
        """Ranges in force, deg (6, 2): the model's own, or narrower after :meth:`set_joint_limits`."""
        return self.arm.joint_limits_deg.copy()

    @property
    def joint_speed_limits_deg_s(self) -> np.ndarray:
        """Current (scaled) joint speed limits, deg/s (6,)."""
        return self._speed.copy()

    @property
    def vel_timeout_s(self) -> float:
        """Current SetVelTimeout, s."""
        return self._vel_timeout_s

    # -------------------------------------------------------------- commands
    def _check_can_move(self) -> None:
        if self._error is not None:
            raise RobotError(f"robot is in error ({self._error_msg}); call reset_error()", code=self._error)
        if not self._activated or not self._homed:
            raise RobotError("robot is not activated and homed; call activate_and_home()")

    def _solve(self, pose: np.ndarray, seed: np.ndarray) -> np.ndarray:
        try:
            return inverse_kinematics(np.asarray(pose, float), seed, self.arm)
        except (UnreachableError, JointLimitError) as exc:
            raise self._set_error(Code.OUT_OF_REACH, f"pose out of reach: {exc}") from exc

    def move_pose(self, pose: np.ndarray) -> None:
        """Queues a joint-interpolated move to a TCP pose (mm, deg).

        Raises:
            RobotError: code 1016 when the pose is unreachable (the arm enters error).
        """
        with self._lock:
            self._check_can_move()
            self._leave_vel_mode()
            q1 = self._solve(pose, self._queue_end_q())
            self._queue.append(QueuedMove(MOVE_POSE, q1, goal_pose=np.asarray(pose, float)))

    def move_lin(self, pose: np.ndarray) -> None:
        """Queues a straight-line move at the current SetCartLinVel (mm, deg).

        Raises:
            RobotError: code 1016 when the goal is unreachable.
        """
        with self._lock:
            self._check_can_move()
            self._leave_vel_mode()
            q1 = self._solve(pose, self._queue_end_q())
            self._queue.append(QueuedMove(MOVE_LIN, q1, np.asarray(pose, float), self._cart_lin_vel))

    def move_joints(self, q_deg: np.ndarray) -> None:
        """Queues a joint-interpolated move to given joint angles (MoveJoints), deg (6,).

        Raises:
            RobotError: code 1007 when a joint is outside its range.
        """
        q1 = np.asarray(q_deg, float)
        if q1.shape != (6,) or not np.all(np.isfinite(q1)):
            raise RobotError(f"MoveJoints needs 6 finite angles in deg, got {q_deg!r}")
        with self._lock:
            self._check_can_move()
            if not within_joint_limits(q1, self.arm):
                raise self._set_error(
                    Code.JOINT_OVER_LIMIT,
                    f"MoveJoints({np.round(q1, 3).tolist()}) outside the joint ranges "
                    f"{self.arm.joint_limits_deg.tolist()}",
                )
            self._leave_vel_mode()
            self._queue.append(QueuedMove(MOVE_JOINTS, q1))

    def move_joints_vel(self, qdot_deg_s: np.ndarray) -> None:
        """Joint velocities, deg/s (6,), each clipped to its (scaled) speed limit.

        Replaces any queued motion; lasts until SetVelTimeout passes without a
        new command, then the joints decelerate to zero.
        """
        v = np.asarray(qdot_deg_s, float)
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            raise RobotError(f"MoveJointsVel needs 6 finite values in deg/s, got {qdot_deg_s!r}")
        with self._lock:
            self._check_can_move()
            if not self._vel_mode:
                self._qdot = self.joint_vel_deg_s()  # continue from the queued move's rates
            self._sync()
            self._queue.clear()
            self._active = None
            self._vel_mode = True
            self._vel_cmd = np.clip(v, -self._speed, self._speed)
            self._vel_cmd_t = self.clock.now()

    def stop(self) -> None:
        """Zero velocity now and clears queued motion (stays activated)."""
        with self._lock:
            self._sync()
            self._queue.clear()
            self._active = None
            self._vel_mode = False
            self._vel_cmd = np.zeros(6)
            self._qdot = np.zeros(6)

    def pause_motion(self) -> None:
        """PauseMotion: holds still; queued motion resumes with :meth:`resume_motion`."""
        with self._lock:
            self._sync()
            self._paused = True
            self._qdot = np.zeros(6)

    def resume_motion(self) -> None:
        """ResumeMotion."""
        with self._lock:
            self._paused = False

    def reset_error(self) -> None:
        """ResetError: leaves the error state."""
        with self._lock:
            self._error, self._error_msg = None, ""

    def wait_idle(self, timeout_s: float) -> None:
        """Advances the simulated clock until the queue is done.

        Raises:
            RobotError: on timeout (simulated s) or when the arm enters an error.
        """
        t_end = self.clock.now() + float(timeout_s)
        while not self.is_idle():
            if self._error is not None:
                raise RobotError(f"motion failed: {self._error_msg}", code=self._error)
            if self.clock.now() >= t_end:
                raise RobotError(f"wait_idle timed out after {timeout_s} s")
            self.clock.sleep(self.clock.substep_s)
        if self._error is not None:
            raise RobotError(f"motion failed: {self._error_msg}", code=self._error)

    def close(self) -> None:
        """Stops the arm and detaches it from the world; safe to call twice."""
        self.stop()
        self.world.remove_sync_hook(self._sync)
        self.world.set_rate_source(None)

    # ----------------------------------------------------------------- reads
    def is_idle(self) -> bool:
        """No queued/active motion and every joint at rest."""
        with self._lock:
            moving = np.any(np.abs(self._qdot) > _IDLE_EPS_DEG_S)
            vel_active = self._vel_mode and np.any(self._vel_target() != 0.0)
            return not (self._queue or self._active is not None or moving or vel_active)

    def joints_deg(self) -> np.ndarray:
        """Measured joints, deg (6,) (with the configured encoder noise)."""
        with self._lock:
            self._sync()
            q = self._q.copy()
        if self.cfg.encoder_noise_deg > 0:
            q = q + self._rng.normal(0.0, self.cfg.encoder_noise_deg, 6)
        return q

    def target_joints_deg(self) -> np.ndarray:
        """Noise-free joint state the simulation integrates, deg (6,)."""
        with self._lock:
            self._sync()
            return self._q.copy()

    def joint_vel_deg_s(self) -> np.ndarray:
        """Joint rates, deg/s (6,)."""
        with self._lock:
            self._sync()
            if self._active is not None and self._qdot_at != self.clock.now():
                self._qdot = self._queued_rates()
                self._qdot_at = self.clock.now()
            return self._qdot.copy()

    def pose(self) -> np.ndarray:
        """TCP pose from the measured joints [x, y, z (mm), alpha, beta, gamma (deg)]."""
        return matrix_to_pose(forward_kinematics(self.joints_deg(), self.arm))

    def cart_vel(self) -> np.ndarray:
        """GetRtCartVel: [vx, vy, vz (mm/s), wx, wy, wz (deg/s)] from the joint rates."""
        with self._lock:
            qdot = self.joint_vel_deg_s()
            q = self._q.copy()
        return tcp_velocity(q, qdot, self.arm)

    def status(self) -> RobotStatus:
        """Activation, homing, error, pause and idle flags."""
        with self._lock:
            return RobotStatus(self._activated, self._homed, self._error, self._paused, self.is_idle())
