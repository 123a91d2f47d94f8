"""The velocity CNN, its Lightning module and its config schema.

Names are imported on first use (PEP 562), so ``servonet.models.config`` (read by
every CLI through :func:`servonet.schemas.register_all`) does not pull in torch.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "OUTPUT_DIM": "servonet.models.cnn",
    "VelocityCNN": "servonet.models.cnn",
    "VelocityRegressor": "servonet.models.regressor",
    "ModelConfig": "servonet.models.config",
    "load_checkpoint": "servonet.models.checkpoint",
    "linear_direction_angle_deg": "servonet.models.metrics",
    "offset_error_mm": "servonet.models.metrics",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
