"""The servonet exception hierarchy: one root, one subclass per stage.

Messages name the file, row, key or value at fault and say what to do.
"""


class ServonetError(Exception):
    """Root of every error servonet raises on purpose."""


class ConfigError(ServonetError):
    """A configuration value is missing, of the wrong type or out of range."""


class KinematicsError(ServonetError):
    """A kinematic computation cannot be carried out."""


class UnreachableError(KinematicsError):
    """The requested pose lies outside the arm's reach."""


class JointLimitError(KinematicsError):
    """Every solution for the requested pose violates a joint range.

    Attributes:
        joint: 1-based joint number (J1..J6) that the closest solution breaks, or None.
        value_deg: that joint's angle in the closest solution, deg.
        range_deg: that joint's ``(min, max)`` range, deg.
        q_deg: the closest solution (all six joints, deg), or None.
    """

    def __init__(
        self,
        message: str,
        joint: int | None = None,
        value_deg: float | None = None,
        range_deg: tuple[float, float] | None = None,
        q_deg: list[float] | None = None,
    ):
        super().__init__(message)
        self.joint, self.value_deg, self.range_deg, self.q_deg = joint, value_deg, range_deg, q_deg


class ReachabilityError(KinematicsError):
    """A target (pose, approach line, grid cell, placement) lies outside the usable workspace.

    Raised by :mod:`servonet.workspace` before anything moves. The message names
    the point, and where a joint is at fault its number, value and range.

    Attributes:
        point: what was checked, e.g. ``"arrival [225.0, 0.0, 17.0]"``.
        joint: 1-based joint number at fault, or None (out of reach, below the floor, singular).
        value_deg: that joint's angle, deg (None without a joint).
        range_deg: that joint's ``(min, max)`` range, deg (None without a joint).
    """

    def __init__(
        self,
        message: str,
        point: str = "",
        joint: int | None = None,
        value_deg: float | None = None,
        range_deg: tuple[float, float] | None = None,
    ):
        super().__init__(message)
        self.point, self.joint, self.value_deg, self.range_deg = point, joint, value_deg, range_deg


class SimError(ServonetError):
    """The simulated world was asked for something it cannot do."""


class RobotError(ServonetError):
    """The robot (simulated or real) is in an error state or refused a command.

    Attributes:
        code: Meca500 error code (e.g. 1007 joint over limit, 1016 out of reach),
            or ``None`` when the error has no robot code.
    """

    def __init__(self, message: str, code: int | None = None):
        super().__init__(message if code is None else f"[{code}] {message}")
        self.code = code


class HardwareError(ServonetError):
    """A hardware adapter (Meca500, USB camera, Bota sensor) failed."""


class DatasetError(ServonetError):
    """A dataset folder is malformed, incomplete or of another configuration."""


class TrainingError(ServonetError):
    """Training cannot start or continue."""


class ExportError(ServonetError):
    """A model cannot be exported, or the export fails its parity check."""


class PolicyError(ServonetError):
    """An exported policy cannot be loaded or does not match the camera."""
