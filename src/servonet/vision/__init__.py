"""Die detection, the policies' reference goal view and the camera-mount correction.

Public API::

    from servonet.vision import MountCorrection, ReferenceView, detect_die

    feats = detect_die(image, DieDetectConfig())  # centroid (px) and area (px²) or None
    corrected = MountCorrection.load("mount.json").apply(image, z_mm=tcp_z)

Names are imported on first use, so ``servonet.vision.config`` (read by every CLI's
schema registration) does not load OpenCV.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "DieDetectConfig": "servonet.vision.config",
    "DieFeatures": "servonet.vision.die",
    "detect_blobs": "servonet.vision.die",
    "detect_die": "servonet.vision.die",
    "MountCorrection": "servonet.vision.mount",
    "depth_offset_mm": "servonet.vision.mount",
    "fit_mount_correction": "servonet.vision.mount",
    "ReferenceView": "servonet.vision.reference",
    "ReferenceViewConfig": "servonet.vision.reference",
    "reference_view": "servonet.vision.reference",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
