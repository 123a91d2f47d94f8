"""The velocity CNN, its Lightning module and its config schema.

Names are imported on first use (PEP 562), so ``servonet.models.config`` (read by
every CLI through :func:`servonet.schemas.register_all`) does not pull in torch.
"""

from importlib import import_module
from typing import Any

_EXPORTS = {
    "OUTPUT_DIM": "servonet.models.cnn",
    "VelocityCNN": "servonet.models.cnn",
    "VelocityRegressor": "servonet.models.regressor",
    "ModelConfig": "servonet.models.config",
    "linear_direction_angle_deg": "servonet.models.metrics",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'servonet.models' has no attribute {name!r}")
    value = getattr(import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
