"""Deployment: export a checkpoint to a policy folder and run it with onnxruntime.

Public API::

    from servonet.deploy import export_policy, Policy

    export_policy("runs/train/x/checkpoints/best.ckpt", "runs/policies/coarse")
    policy = Policy.load("runs/policies/coarse")  # or "models:/servonet-coarse@champion"
    policy.check_camera(camera.size_hw)
    v = policy.predict(frame.image)  # (6,) raw

Names are imported on first use, so ``servonet.deploy.config`` (needed by every
CLI's schema registration) does not pull in torch or onnxruntime.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "dataset_frames": "servonet.deploy.export",
    "export_onnx": "servonet.deploy.export",
    "export_policy": "servonet.deploy.export",
    "export_torchscript": "servonet.deploy.export",
    "policy_metadata": "servonet.deploy.export",
    "load_network": "servonet.deploy.checkpoint",
    "training_record": "servonet.deploy.checkpoint",
    "ONNX_FILE": "servonet.deploy.files",
    "POLICY_FILE": "servonet.deploy.files",
    "TORCHSCRIPT_FILE": "servonet.deploy.files",
    "Policy": "servonet.deploy.policy",
    "RegisteredPolicy": "servonet.deploy.fetch",
    "fetch_policy": "servonet.deploy.fetch",
    "log_policy": "servonet.deploy.registry",
    "model_requirements": "servonet.deploy.registry",
    "register_policy": "servonet.deploy.registry",
    "registered_name": "servonet.deploy.registry",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
