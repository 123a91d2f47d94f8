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
    """Every solution for the requested pose violates a joint range."""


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


class SafetyError(ServonetError):
    """The safety supervisor stopped the arm for a reason that ends the run."""
