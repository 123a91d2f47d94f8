"""The Meca500's controller state machine on top of a :class:`servonet.devices.Robot`.

:class:`TwinArm` turns protocol commands into calls on the simulated robot and
keeps what the real controller keeps: activation and homing, the error state
with its code, pause/clear, and one ordered motion queue in which motion
commands, motion-queue settings (``SetVelTimeout``, ``SetJointVelLimit``,
``SetCartLinVel``) and checkpoints wait their turn. An item leaves the queue
only when the arm is idle, except that a ``MoveJointsVel`` replaces a running
``MoveJointsVel`` at once (velocity streaming). A checkpoint's ``[3030]`` is
therefore sent exactly when every motion queued before it has finished, and
before the end-of-block status that follows.

The arm underneath is a :class:`servonet.sim.SimRobot` (its speed limits,
accelerations, velocity timeout, joint-limit halts and error codes). The twin
feeds it one motion at a time; PauseMotion stops it and ResumeMotion re-issues
the interrupted move to its original target.

Every method expects the caller to hold the world lock (the world's clock thread
advances the same robot). Replies are :class:`~servonet.twin.protocol.Reply`.
"""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass

from servonet.devices import SETTING_RANGES
from servonet.errors import JointLimitError, RobotError, ServonetError, UnreachableError
from servonet.meca500_codes import Code
from servonet.sim import SimRobot
from servonet.twin import limits
from servonet.twin.protocol import Reply, csv, floats

__all__ = ["TwinArm", "ArmDefaults", "error_code_of"]

log = logging.getLogger(__name__)

_MOVES = {"MovePose", "MoveLin", "MoveJoints", "MoveJointsVel"}
_QUEUED_SETTINGS = {"SetVelTimeout", "SetJointVelLimit", "SetCartLinVel"}
_ERROR_TEXT = {
    Code.OUT_OF_REACH: "Pose out of reach.",
    Code.JOINT_OVER_LIMIT: "Joint over limit.",
    Code.SINGULARITY_ERR: "Singularity.",
    Code.ERROR_MOTION: "Motion error.",
}
_CHECKPOINT_RANGE = (1, 8191)


@dataclass(frozen=True)
class ArmDefaults:
    """Values restored at every activation, as on the real controller.

    Attributes:
        vel_timeout_s: SetVelTimeout default, s.
        joint_vel_limit_percent: SetJointVelLimit default, %.
        cart_lin_vel_mm_s: SetCartLinVel default, mm/s.
    """

    vel_timeout_s: float = 0.05
    joint_vel_limit_percent: float = 100.0
    cart_lin_vel_mm_s: float = 150.0


@dataclass
class _Item:
    name: str
    values: list[float]


def error_code_of(exc: BaseException) -> int:
    """The Meca500 code for an exception of the simulated robot."""
    if isinstance(exc, RobotError) and exc.code is not None:
        return int(exc.code)
    if isinstance(exc, UnreachableError):
        return Code.OUT_OF_REACH
    if isinstance(exc, JointLimitError):
        return Code.JOINT_OVER_LIMIT
    return Code.ERROR_MOTION


class TwinArm:
    """Controller state of one twin robot.

    Args:
        robot: the simulated arm (it owns limits, the velocity timeout and kinematics).
        defaults: settings restored at activation.
        discards_checkpoints: send ``[3040]`` for checkpoints dropped by ClearMotion or
            an error (firmware >= 10.2.1, where mecademicpy waits for it).
    """

    def __init__(self, robot: SimRobot, defaults: ArmDefaults, discards_checkpoints: bool):
        self._robot = robot
        self._defaults = defaults
        self._discards = discards_checkpoints
        self.activated = False
        self.homed = False
        self.paused = False
        self.error_code: int | None = None
        self._queue: deque[_Item] = deque()
        self._current: _Item | None = None
        self._events: list[Reply] = []
        self._last_status: str | None = None
        self._limits = limits.JointLimits(robot)

    # -------------------------------------------------------------- status
    def status(self) -> Reply:
        """``[2007][activated,homed,sim,error,paused,eob,eom]``."""
        eom = self._robot.is_idle()
        eob = eom and self._current is None and not self._queue
        flags = (self.activated, self.homed, False, self.error_code is not None, self.paused, eob, eom)
        return Reply(Code.STATUS_ROBOT, ",".join(str(int(f)) for f in flags))

    def drain(self) -> list[Reply]:
        """Asynchronous events since the last call, plus a status push if it changed."""
        out, self._events = self._events, []
        status = self.status()
        if status.data != self._last_status:
            self._last_status = status.data
            out.append(status)
        return out

    def rt_messages(self, t_us: int) -> list[Reply]:
        """One cycle of real-time data, all with timestamp ``t_us``."""
        q = self._robot.joints_deg()
        pose = self._robot.pose()
        vel = self._robot.cart_vel()
        return [
            Reply(Code.RT_TARGET_JOINT_POS, f"{t_us},{csv(q)}"),
            Reply(Code.RT_TARGET_CART_POS, f"{t_us},{csv(pose)}"),
            Reply(Code.RT_JOINT_POS, f"{t_us},{csv(q)}"),
            Reply(Code.RT_CART_POS, f"{t_us},{csv(pose)}"),
            Reply(Code.RT_CART_VEL, f"{t_us},{csv(vel)}"),
            Reply(Code.RT_CYCLE_END, f"{t_us}"),
        ]

    # ------------------------------------------------------------ commands
    def command(self, name: str, args: list[str]) -> list[Reply]:
        """Handles one motion/state command; returns its immediate replies."""
        if name == "ActivateRobot":
            return self._activate()
        if name == "DeactivateRobot":
            self._halt(clear=True)
            self.activated = self.homed = False
            return [Reply(Code.DEACTIVATED, "Motors deactivated.")]
        if name == "Home":
            if not self.activated:
                return [Reply(Code.NOT_ACTIVATED, "Motors are not activated.")]
            if self.homed:
                return [Reply(Code.HOME_ALREADY, "Homing already done.")]
            self._robot.activate_and_home()
            self.homed = True
            return [Reply(Code.HOME_DONE, "Homing done.")]
        if name == "PauseMotion":
            self._halt(clear=False)
            self.paused = True
            return [Reply(Code.PAUSE_MOTION, "Motion paused.")]
        if name == "ResumeMotion":
            if self.error_code is None and self.paused:
                self.paused = False
                if self._current is not None and self._current.name != "MoveJointsVel":
                    self._start(self._current)  # continue the interrupted move to its target
            return [Reply(Code.RESUME_MOTION, "Motion resumed.")]
        if name == "ClearMotion":
            self._halt(clear=True)
            self.paused = True
            return [Reply(Code.CLEAR_MOTION, "The motion was cleared.")]
        if name == "ResetError":
            if self.error_code is None:
                return [Reply(Code.NO_ERROR_RESET, "There was no error to reset.")]
            self.error_code = None
            self._robot.reset_error()
            return [Reply(Code.ERROR_RESET, "The error was reset.")]
        if name == "SetCheckpoint":
            vals = floats(args, 1)
            if vals is None or not _CHECKPOINT_RANGE[0] <= vals[0] <= _CHECKPOINT_RANGE[1]:
                return [Reply(Code.ARG_ERR, f"Argument error: SetCheckpoint({','.join(args)}).")]
            if self.error_code is not None:  # refused: the client must not wait for it
                return (
                    [Reply(Code.CHECKPOINT_DISCARDED, str(int(vals[0])))]
                    if self._discards
                    else [Reply(Code.ALREADY_ERR, "The robot is in error.")]
                )
            self._queue.append(_Item(name, vals))
            self.advance()
            return []
        if name in limits.COMMANDS:
            return self._limits.command(name, args, self.activated)
        if name in _MOVES or name in _QUEUED_SETTINGS:
            return self._enqueue(name, args)
        return [Reply(Code.UNKNOWN_CMD, f"Unknown command: {name}.")]

    def _activate(self) -> list[Reply]:
        if self.activated:
            return [Reply(Code.ALREADY_ACTIVATED, "Motors already activated.")]
        self.activated = True
        self.paused = False
        d = self._defaults
        self._robot.set_vel_timeout(d.vel_timeout_s)
        self._robot.set_joint_vel_limit(d.joint_vel_limit_percent)
        self._robot.set_cart_lin_vel(d.cart_lin_vel_mm_s)
        return [Reply(Code.ACTIVATED, "Motors activated.")]

    def _enqueue(self, name: str, args: list[str]) -> list[Reply]:
        if not self.activated:
            return [Reply(Code.NOT_ACTIVATED, "Motors are not activated.")]
        if not self.homed:
            return [Reply(Code.NOT_HOMED, "Homing has not been performed.")]
        if self.error_code is not None:
            return [Reply(Code.ALREADY_ERR, "The robot is in error.")]
        vals = floats(args, 1 if name in _QUEUED_SETTINGS else 6)
        if vals is None:
            return [Reply(Code.ARG_ERR, f"Argument error: {name}({','.join(args)}).")]
        if name in SETTING_RANGES:
            lo, hi = SETTING_RANGES[name]
            if not lo <= vals[0] <= hi:
                return [Reply(Code.ARG_ERR, f"Argument error: {name}({args[0]}) outside [{lo}, {hi}].")]
        self._queue.append(_Item(name, vals))
        self.advance()
        return []

    # ------------------------------------------------------------ execution
    def advance(self) -> None:
        """Starts queued items the arm can take now (call after commands and every cycle).

        Also picks up an error the robot entered on its own while moving (a MoveLin
        path leaving the workspace).
        """
        sim_error = self._robot.status().error_code
        if sim_error is not None and self.error_code is None:
            self.fail(int(sim_error), _ERROR_TEXT.get(int(sim_error), "Motion error."))
        if self._current is not None and not self.paused and self._robot.is_idle():
            self._current = None
        while self._queue and self.error_code is None and not self.paused:
            head = self._queue[0]
            replaces_velocity = (
                head.name == "MoveJointsVel" and self._current is not None and self._current.name == "MoveJointsVel"
            )
            if self._current is not None and not replaces_velocity:
                return
            self._queue.popleft()
            if head.name == "SetCheckpoint":
                self._events.append(Reply(Code.CHECKPOINT_REACHED, str(int(head.values[0]))))
            elif head.name in _QUEUED_SETTINGS:
                self._apply_setting(head)
            else:
                self._start(head)

    def fail(self, code: int, message: str) -> None:
        """Enters the error state: the motion stops, the queue is dropped."""
        if self.error_code is None:
            log.info("twin: robot error %d: %s", code, message)
            self._events.append(Reply(code, message))
        self.error_code = code
        self._halt(clear=True)
        self.paused = True

    def connection_lost(self) -> None:
        """The control client went away: the controller pauses the motion."""
        self._halt(clear=False)
        self.paused = True

    def _apply_setting(self, item: _Item) -> None:
        v = item.values[0]
        if item.name == "SetVelTimeout":
            self._robot.set_vel_timeout(v)
        elif item.name == "SetJointVelLimit":
            self._robot.set_joint_vel_limit(v)
        else:
            self._robot.set_cart_lin_vel(v)

    def _start(self, item: _Item) -> None:
        try:
            if item.name == "MoveJointsVel":
                self._robot.move_joints_vel(item.values)
            elif item.name == "MovePose":
                self._robot.move_pose(item.values)
            elif item.name == "MoveLin":
                self._robot.move_lin(item.values)
            else:
                self._robot.move_joints(item.values)
        except ServonetError as e:
            self.fail(error_code_of(e), f"{item.name}({csv(item.values)}): {e}")
            return
        self._current = item

    def _halt(self, clear: bool) -> None:
        self._robot.stop()
        if clear:
            dropped = [it for it in self._queue if it.name == "SetCheckpoint"]
            self._queue.clear()
            self._current = None
            if self._discards:
                self._events.extend(Reply(Code.CHECKPOINT_DISCARDED, str(int(it.values[0]))) for it in dropped)
