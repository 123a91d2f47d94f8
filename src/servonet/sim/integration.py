"""The simulated arm's motion state and its integration on the simulated clock.

No dynamics: the clock calls :meth:`ArmIntegrator.step` every substep and the
arm integrates its joint state from the active command:

* queued moves (MovePose and MoveJoints: :class:`~servonet.sim.motion.JointMove`;
  MoveLin: :class:`~servonet.sim.motion.LinearMove`) run one after the other.
  They are analytic in time, so they are evaluated lazily: when something reads
  the arm or renders the world (:class:`~servonet.sim.robot.SimRobot` registers
  :meth:`ArmIntegrator._sync` as the world's sync hook), and at least every
  ``move_lin_ik_period_s`` of motion so the IK seed chain stays continuous and a
  path leaving the workspace is caught. Joint rates of a queued move are a
  central difference of the analytic motion at the read time;
* velocity mode (MoveJointsVel): acceleration-limited joint velocities; each
  joint halts ``joint_limit_margin_deg`` before its range without error;
  without a new command within SetVelTimeout every joint decelerates to zero.

A path that fails (IK out of reach, joint over limit) puts the arm in error
with the Meca500 code; :class:`~servonet.sim.robot.SimRobot` is the command
surface on top of this state.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from servonet.errors import JointLimitError, RobotError, UnreachableError
from servonet.kinematics import ArmModel
from servonet.meca500_codes import Code
from servonet.sim.clock import SimClock
from servonet.sim.config import SimRobotConfig
from servonet.sim.motion import JointMove, LinearMove
from servonet.sim.world import SimWorld

__all__ = ["MOVE_JOINTS", "MOVE_LIN", "MOVE_POSE", "ArmIntegrator", "QueuedMove"]

MOVE_POSE, MOVE_LIN, MOVE_JOINTS = "pose", "lin", "joints"


@dataclass(frozen=True)
class QueuedMove:
    """One queued motion command.

    Attributes:
        kind: ``MOVE_POSE`` | ``MOVE_LIN`` | ``MOVE_JOINTS``.
        end_q_deg: (6,) joints at its end, deg (the seed of the next move's IK).
        goal_pose: ``[x, y, z, alpha, beta, gamma]`` (mm, deg) of pose and line moves, else None.
        lin_speed_mm_s: SetCartLinVel when a line move was queued, mm/s, else None.
    """

    kind: str
    end_q_deg: np.ndarray
    goal_pose: np.ndarray | None = None
    lin_speed_mm_s: float | None = None


class ArmIntegrator:
    """Joint state, queued moves and velocity mode of the simulated arm (Meca500 units).

    Args:
        cfg: ``conf/robot/sim.yaml``.
        world: the world whose joints it drives.
        clock: the simulated clock (its lock guards the state).
        arm: arm model (limits and DH).
    """

    def __init__(self, cfg: SimRobotConfig, world: SimWorld, clock: SimClock, arm: ArmModel):
        self.cfg = cfg
        self.world = world
        self.clock = clock
        self.arm = arm
        self._lock = clock.lock
        self._accel = np.asarray(cfg.joint_accel_deg_s2, float)
        self._speed = arm.joint_speed_limits_deg_s.copy()  # SetJointVelLimit scales it
        self._vel_timeout_s = float(cfg.vel_timeout_s)
        self._q = np.asarray(cfg.initial_joints_deg, float).copy()
        self._qdot = np.zeros(6)
        self._queue: deque[QueuedMove] = deque()
        self._active: JointMove | LinearMove | None = None  # the running queued move
        self._active_end_q = self._q
        self._active_t0 = 0.0  # its start on the clock, s
        self._eval_elapsed = 0.0  # motion time at which _q was last evaluated, s
        self._qdot_at: float | None = None  # clock time the cached queued-move _qdot belongs to
        self._vel_mode = False
        self._vel_cmd = np.zeros(6)
        self._vel_cmd_t = -np.inf
        self._activated = bool(cfg.start_activated)
        self._homed = bool(cfg.start_activated)
        self._paused = False
        self._error: int | None = None
        self._error_msg = ""

    def _set_error(self, code: int, message: str) -> RobotError:
        self._sync()
        self._error, self._error_msg = code, message
        self._queue.clear()
        self._active = None
        self._vel_mode = False
        self._qdot = np.zeros(6)
        return RobotError(message, code=code)

    def _queue_end_q(self) -> np.ndarray:
        """Joints at the end of everything queued (seed for the next IK)."""
        for item in reversed(self._queue):
            return item.end_q_deg
        if self._active is not None:
            return self._active_end_q
        return self._q

    def _leave_vel_mode(self) -> None:
        """A queued move after velocity mode starts from rest (a running velocity move stops)."""
        if self._vel_mode:
            self._vel_mode = False
            self._vel_cmd = np.zeros(6)
            self._qdot = np.zeros(6)

    def _vel_target(self) -> np.ndarray:
        if self.clock.now() - self._vel_cmd_t > self._vel_timeout_s:
            return np.zeros(6)
        return self._vel_cmd

    def step(self, dt_s: float, t_s: float) -> None:
        """Advances the arm by ``dt_s`` to time ``t_s`` (called by the clock)."""
        if self._error is not None or not self._activated:
            self._qdot = np.zeros(6)
            return
        if self._paused:
            self._active_t0 += dt_s  # a paused move resumes where it stopped
            self._qdot = np.zeros(6)
            return
        if self._vel_mode:
            self._step_velocity(dt_s)
            self.world.set_joints(self._q)
        else:
            self._step_queue(dt_s, t_s)

    def _step_velocity(self, dt_s: float) -> None:
        lim = self.arm.joint_limits_deg
        margin = self.cfg.joint_limit_margin_deg
        hi, lo = lim[:, 1] - margin, lim[:, 0] + margin
        a = self._accel
        allow_up = np.sqrt(2.0 * a * np.maximum(hi - self._q, 0.0))
        allow_down = np.sqrt(2.0 * a * np.maximum(self._q - lo, 0.0))
        target = np.clip(self._vel_target(), -allow_down, allow_up)
        qdot = self._qdot + np.clip(target - self._qdot, -a * dt_s, a * dt_s)
        qdot = np.clip(qdot, -allow_down, allow_up)
        q = self._q + qdot * dt_s
        over, under = (qdot > 0) & (q > hi), (qdot < 0) & (q < lo)
        q = np.where(over, np.maximum(self._q, hi), q)
        q = np.where(under, np.minimum(self._q, lo), q)
        qdot = np.where(over | under, 0.0, qdot)
        self._q, self._qdot = q, qdot

    def _start_next(self, t_start_s: float) -> None:
        item = self._queue.popleft()
        if item.kind == MOVE_LIN:
            assert item.goal_pose is not None and item.lin_speed_mm_s is not None  # set by every MOVE_LIN
            c = self.cfg
            self._active = LinearMove(
                self._q,
                item.goal_pose,
                item.lin_speed_mm_s,
                c.cart_lin_acc_mm_s2,
                c.cart_ang_vel_deg_s,
                c.cart_ang_acc_deg_s2,
                self.arm,
            )
        else:  # MOVE_POSE | MOVE_JOINTS
            self._active = JointMove(self._q, item.end_q_deg, self._speed, self._accel)
        self._active_end_q = item.end_q_deg
        self._active_t0 = t_start_s
        self._eval_elapsed = 0.0
        self._qdot_at = None

    def _evaluate(self, elapsed_s: float) -> None:
        """Sets ``_q`` to the active move at ``elapsed_s``; a failing IK puts the arm in error."""
        if self._active is None:
            return
        try:
            q = self._active.sample(elapsed_s, self._q)
        except UnreachableError as exc:
            self._active = None
            self._set_error(Code.OUT_OF_REACH, f"MoveLin path leaves the workspace: {exc}")
            return
        except JointLimitError as exc:
            self._active = None
            self._set_error(Code.JOINT_OVER_LIMIT, f"MoveLin path crosses a joint limit: {exc}")
            return
        self._q = q
        self._eval_elapsed = elapsed_s
        self.world.set_joints(q)

    def _sync(self) -> None:
        """Brings ``_q`` (and the world) up to the clock while a queued move runs."""
        with self._lock:
            motion = self._active
            if motion is None or self._vel_mode:
                return
            elapsed = min(self.clock.now() - self._active_t0, motion.duration_s)
            if elapsed != self._eval_elapsed:
                self._evaluate(elapsed)

    def _queued_rates(self) -> np.ndarray:
        """Joint rates of the active move at the current time, deg/s.

        Central difference of the analytic move over ``rate_difference_s``
        (one-sided at the ends): second-order exact, so GetRtCartVel's
        direction does not depend on the clock's substep.
        """
        motion = self._active
        if motion is None:
            return np.zeros(6)
        elapsed = min(self.clock.now() - self._active_t0, motion.duration_s)
        if elapsed <= 0.0 or elapsed >= motion.duration_s:
            return np.zeros(6)
        half = 0.5 * self.cfg.rate_difference_s
        t0, t1 = max(elapsed - half, 0.0), min(elapsed + half, motion.duration_s)
        try:
            q0, q1 = motion.sample(t0, self._q), motion.sample(t1, self._q)
        except (UnreachableError, JointLimitError):
            return np.zeros(6)
        return (q1 - q0) / (t1 - t0)

    def _step_queue(self, dt_s: float, t_s: float) -> None:
        if self._active is None:
            self._qdot = np.zeros(6)
            if not self._queue:
                return
            self._start_next(t_s - dt_s)
        motion = self._active
        if motion is None:  # _start_next always sets one
            return
        elapsed = t_s - self._active_t0
        if elapsed >= motion.duration_s:
            self._evaluate(motion.duration_s)
            if self._active is None:  # error
                return
            end_t = self._active_t0 + motion.duration_s
            self._active = None
            self._qdot = np.zeros(6)
            if self._queue:
                self._start_next(end_t)
        elif elapsed - self._eval_elapsed >= self.cfg.move_lin_ik_period_s:
            self._evaluate(elapsed)
