"""User joint limits on the twin: ``SetJointLimits``, ``SetJointLimitsCfg`` and their Get commands.

As on the Meca500 (mecademicpy 3.0.3, ``robot.py``): ``SetJointLimits(n, lo, hi)``
redefines joint n's range, which must stay inside the arm's own range (``(n, 0, 0)``
restores it); the user ranges take effect only while ``SetJointLimitsCfg(1)``;
both need the robot deactivated (``[1026]`` otherwise). ``GetJointLimits(n)``
answers the range in force, ``GetJointLimits(-n)`` the user-defined one. The
simulated arm enforces the ranges in force (:meth:`servonet.sim.SimRobot.set_joint_limits`,
which refuses anything wider than its own), so the twin can only narrow them.
"""

from __future__ import annotations

from servonet.errors import RobotError
from servonet.meca500_codes import Code
from servonet.sim import SimRobot
from servonet.twin.protocol import Reply, csv, floats

__all__ = ["COMMANDS", "JointLimits"]

COMMANDS = ("SetJointLimits", "SetJointLimitsCfg", "GetJointLimits", "GetJointLimitsCfg")


class JointLimits:
    """The user joint ranges of one twin robot and whether they are enabled.

    Args:
        robot: the simulated arm; its own ranges (``robot.model_arm``) bound every user range.
    """

    def __init__(self, robot: SimRobot):
        self._robot = robot
        self._own = robot.model_arm.joint_limits_deg.copy()
        self._user = self._own.copy()
        self._enabled = False

    def command(self, name: str, args: list[str], activated: bool) -> list[Reply]:
        """Handles one of :data:`COMMANDS`; returns its replies."""
        if name == "GetJointLimitsCfg":
            return [Reply(Code.GET_JOINT_LIMITS_CFG, str(int(self._enabled)))]
        if name == "GetJointLimits":
            vals = floats(args, 1)
            if vals is None or int(vals[0]) != vals[0] or not 1 <= abs(int(vals[0])) <= 6:
                return [Reply(Code.ARG_ERR, f"Argument error: GetJointLimits({','.join(args)}).")]
            n = int(vals[0])
            lim = self._user if n < 0 else self._robot.joint_limits_deg
            return [Reply(Code.GET_JOINT_LIMITS, f"{abs(n)},{csv(lim[abs(n) - 1])}")]
        if activated:
            return [Reply(Code.MUST_BE_DEACTIVATED, f"{name} is available only when the robot is deactivated.")]
        if name == "SetJointLimitsCfg":
            vals = floats(args, 1)
            if vals is None or vals[0] not in (0.0, 1.0):
                return [Reply(Code.ARG_ERR, f"Argument error: SetJointLimitsCfg({','.join(args)}).")]
            self._enabled = bool(vals[0])
            self._apply()
            return [
                Reply(Code.SET_JOINT_LIMITS_CFG, f"User-defined joint limits {'en' if self._enabled else 'dis'}abled.")
            ]
        return self._set(args)

    def _set(self, args: list[str]) -> list[Reply]:
        vals = floats(args, 3)
        if vals is None or int(vals[0]) != vals[0] or not 1 <= int(vals[0]) <= 6:
            return [Reply(Code.ARG_ERR, f"Argument error: SetJointLimits({','.join(args)}).")]
        j, lo, hi = int(vals[0]) - 1, vals[1], vals[2]
        user = self._user.copy()
        user[j] = self._own[j] if lo == hi == 0.0 else (lo, hi)
        try:
            self._robot.check_joint_limits(user)
        except RobotError as exc:
            return [Reply(Code.ARG_ERR, f"Argument error: SetJointLimits({','.join(args)}): {exc}")]
        self._user = user
        self._apply()
        return [Reply(Code.SET_JOINT_LIMITS, f"Joint {j + 1} limits set to [{user[j, 0]:g}, {user[j, 1]:g}].")]

    def _apply(self) -> None:
        self._robot.set_joint_limits(self._user if self._enabled else self._own)
