"""The die in one image: OpenCV blob detection (HSV threshold, largest blob, holes filled).

Shared by the IBVS peer (:mod:`servonet.evaluation.ibvs`), the policies' reference
view (:mod:`servonet.vision.reference`, at export) and the mount calibration.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from servonet.vision.config import DieDetectConfig

__all__ = ["DieFeatures", "detect_die"]


@dataclass(frozen=True)
class DieFeatures:
    """The die blob in one image.

    Attributes:
        u_px: centroid column, px.
        v_px: centroid row, px.
        area_px: blob area (holes filled), px².
    """

    u_px: float
    v_px: float
    area_px: float


def detect_die(image_rgb: np.ndarray, cfg: DieDetectConfig) -> DieFeatures | None:
    """Finds the die: largest bright, unsaturated blob.

    Args:
        image_rgb: (H, W, 3) uint8 RGB.
        cfg: thresholds (``value_min``, ``saturation_max``, ``min_area_px``, ``morph_kernel_px``).

    Returns:
        The blob's features, or None when no blob reaches ``min_area_px``.
    """
    hsv = cv2.cvtColor(np.ascontiguousarray(image_rgb), cv2.COLOR_RGB2HSV)
    mask = cv2.inRange(hsv, (0, 0, cfg.value_min), (180, cfg.saturation_max, 255))
    if cfg.morph_kernel_px > 1:
        kernel = np.ones((cfg.morph_kernel_px, cfg.morph_kernel_px), np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return None
    blob = max(contours, key=cv2.contourArea)
    m = cv2.moments(blob)
    if m["m00"] < cfg.min_area_px:
        return None
    return DieFeatures(m["m10"] / m["m00"], m["m01"] / m["m00"], m["m00"])
