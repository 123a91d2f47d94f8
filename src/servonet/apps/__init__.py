"""Applications built from the stages: ``servonet-servo``'s one recorded run.

Public API::

    from servonet.apps import servo

    result = servo(cfg)  # cfg = composed conf/servo.yaml

Names are imported on first use, so ``servonet.apps.config`` (read by every
CLI's schema registration) does not pull in the rig, onnxruntime or video.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "PolicyPathsConfig": "servonet.apps.config",
    "ServoConfig": "servonet.apps.config",
    "ServoRecordConfig": "servonet.apps.config",
    "log_to_mlflow": "servonet.apps.servo",
    "servo": "servonet.apps.servo",
    "VideoRecorder": "servonet.apps.video",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
