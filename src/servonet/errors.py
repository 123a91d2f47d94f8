"""The servonet exception hierarchy: one root, one subclass per stage.

Messages name the file, row, key or value at fault and say what to do.

Every class carries the exit code a command-line app ends with when it stops on
that error (:mod:`servonet.cli.app` prints the message as one line instead of a
traceback). The codes of every servonet command::

    0    success
    1    an unexpected error (a bug: the traceback is printed); servonet-data check: problems found
    2    ConfigError: a setting out of range or unset, an out= that already holds a record
    3    servonet-servo: the run ended without reaching the die (apps.servo.EXIT_NOT_REACHED)
    4    servonet-workspace: the grid or the region does not fit (cli.workspace.EXIT_DOES_NOT_FIT)
    10   DatasetError             13   KinematicsError (ReachabilityError, pose out of reach, joint limit)
    11   TrainingError            14   RobotError, HardwareError, SimError
    12   ExportError, PolicyError
    130  InterruptedRunError, or Ctrl-C / SIGINT
"""


class ServonetError(Exception):
    """Root of every error servonet raises on purpose."""

    exit_code: int = 1


class ConfigError(ServonetError):
    """A configuration value is missing, of the wrong type or out of range."""

    exit_code = 2


class KinematicsError(ServonetError):
    """A kinematic computation cannot be carried out."""

    exit_code = 13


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

    exit_code = 14


class RobotError(ServonetError):
    """The robot (simulated or real) is in an error state or refused a command.

    Attributes:
        code: Meca500 error code (e.g. 1007 joint over limit, 1016 out of reach),
            or ``None`` when the error has no robot code.
    """

    exit_code = 14

    def __init__(self, message: str, code: int | None = None):
        super().__init__(message if code is None else f"[{code}] {message}")
        self.code = code


class HardwareError(ServonetError):
    """A hardware adapter (Meca500, USB camera, Bota sensor) failed."""

    exit_code = 14


class DatasetError(ServonetError):
    """A dataset folder is malformed, incomplete or of another configuration."""

    exit_code = 10


class TrainingError(ServonetError):
    """Training cannot start or continue."""

    exit_code = 11


class ExportError(ServonetError):
    """A model cannot be exported, or the export fails its parity check."""

    exit_code = 12


class PolicyError(ServonetError):
    """An exported policy cannot be loaded or does not match the camera."""

    exit_code = 12


EXIT_INTERRUPTED = 130
"""Exit code of an app stopped by Ctrl-C / SIGINT (128 + 2, the shell's convention)."""


class InterruptedRunError(ServonetError):
    """Ctrl-C / SIGINT stopped a run after it kept what it had (the message says where)."""

    exit_code = EXIT_INTERRUPTED
