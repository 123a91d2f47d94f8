"""The servonet exception hierarchy: one root, one subclass per stage.

Messages name the file, row, key or value at fault and say what to do.

Every class carries the exit code a command-line app ends with when it stops on
that error (:mod:`servonet.cli.app` prints the message as one line instead of a
traceback)::

    0    success                      5    ExportError, PolicyError
    1    unexpected error (a bug)     6    KinematicsError (pose out of reach, joint limit)
    2    ConfigError                  7    RobotError, HardwareError, SimError
    3    DatasetError                 8    SafetyError
    4    TrainingError                130  Interrupted, or Ctrl-C / SIGINT
"""


class ServonetError(Exception):
    """Root of every error servonet raises on purpose."""

    exit_code: int = 1


class ConfigError(ServonetError):
    """A configuration value is missing, of the wrong type or out of range."""

    exit_code = 2


class KinematicsError(ServonetError):
    """A kinematic computation cannot be carried out."""

    exit_code = 6


class UnreachableError(KinematicsError):
    """The requested pose lies outside the arm's reach."""


class JointLimitError(KinematicsError):
    """Every solution for the requested pose violates a joint range."""


class SimError(ServonetError):
    """The simulated world was asked for something it cannot do."""

    exit_code = 7


class RobotError(ServonetError):
    """The robot (simulated or real) is in an error state or refused a command.

    Attributes:
        code: Meca500 error code (e.g. 1007 joint over limit, 1016 out of reach),
            or ``None`` when the error has no robot code.
    """

    exit_code = 7

    def __init__(self, message: str, code: int | None = None):
        super().__init__(message if code is None else f"[{code}] {message}")
        self.code = code


class HardwareError(ServonetError):
    """A hardware adapter (Meca500, USB camera, Bota sensor) failed."""

    exit_code = 7


class DatasetError(ServonetError):
    """A dataset folder is malformed, incomplete or of another configuration."""

    exit_code = 3


class TrainingError(ServonetError):
    """Training cannot start or continue."""

    exit_code = 4


class ExportError(ServonetError):
    """A model cannot be exported, or the export fails its parity check."""

    exit_code = 5


class PolicyError(ServonetError):
    """An exported policy cannot be loaded or does not match the camera."""

    exit_code = 5


class SafetyError(ServonetError):
    """The safety supervisor stopped the arm for a reason that ends the run."""

    exit_code = 8


EXIT_INTERRUPTED = 130
"""Exit code of an app stopped by Ctrl-C / SIGINT (128 + 2, the shell's convention)."""


class Interrupted(ServonetError):
    """Ctrl-C / SIGINT stopped a run after it kept what it had (the message says where)."""

    exit_code = EXIT_INTERRUPTED
