"""The die in one image: OpenCV blob detection (HSV threshold, largest blob, holes filled).

Shared by the IBVS peer (:mod:`servonet.evaluation.ibvs`), the policies' reference
view (:mod:`servonet.vision.reference`, at export), the mount calibration and the yaw
servoed from the image (:mod:`servonet.control.image_yaw`), which reads the blob's edge
orientation: the angle of its minimum-area rectangle (``cv2.minAreaRect``), folded into
[-45, 45) deg (a die's top face is a square). Seen from above by a camera that does not
mirror, it grows as the camera turns about base z (counter-clockwise from above) and
shrinks as the die does. On the sim at the default thresholds it is within 0.2 deg of
that geometry from z = 190 to the arrival, the die anywhere in view not touching the
border (``tests/test_image_yaw.py``); a blob cut by the border (``on_border``) is not a square.
:func:`detect_blobs` gives every blob with its shape (how much of its minimum-area rectangle
it fills, the rectangle's aspect, its circularity), so a caller can tell the die's square from a
bright cylinder or an elongated box beside it (:mod:`servonet.control.image_xy`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from servonet.kinematics import fold_yaw_deg
from servonet.vision.config import DieDetectConfig

__all__ = ["DieFeatures", "detect_blobs", "detect_die"]


@dataclass(frozen=True)
class DieFeatures:
    """The die blob in one image.

    Attributes:
        u_px: centroid column, px.
        v_px: centroid row, px.
        area_px: blob area (holes filled), px².
        angle_deg: edge orientation of the blob's minimum-area rectangle in image coordinates
            (u right, v down), folded into [-45, 45), deg.
        on_border: the blob touches the image's border (its outline is cut there).
        fill: the blob's area over its minimum-area rectangle's, (0, 1] (a square ~1, a disc π/4).
        aspect: the rectangle's short side over its long side, (0, 1] (a square 1).
        circularity: ``4π area / perimeter²`` of the pixel outline, (0, 1]: a disc ~0.9 (its
            staircase outline), a square 0.785 on the pixel axes and less turned (the staircase
            lengthens its outline): on the sim's renders the die read 0.41-0.79.
    """

    u_px: float
    v_px: float
    area_px: float
    angle_deg: float
    on_border: bool
    fill: float = 1.0
    aspect: float = 1.0
    circularity: float = 0.785


def detect_die(image_rgb: np.ndarray, cfg: DieDetectConfig) -> DieFeatures | None:
    """Finds the die: largest bright, unsaturated blob.

    Args:
        image_rgb: (H, W, 3) uint8 RGB.
        cfg: thresholds (``value_min``, ``saturation_max``, ``min_area_px``, ``morph_kernel_px``).

    Returns:
        The blob's features, or None when no blob reaches ``min_area_px``.
    """
    blobs = detect_blobs(image_rgb, cfg, largest_only=True)
    return blobs[0] if blobs else None


def detect_blobs(image_rgb: np.ndarray, cfg: DieDetectConfig, largest_only: bool = False) -> list[DieFeatures]:
    """Every bright, unsaturated blob of ``min_area_px`` or more, largest first (holes filled).

    Args:
        image_rgb: (H, W, 3) uint8 RGB.
        cfg: thresholds, as for :func:`detect_die`.
        largest_only: the largest blob only (``detect_die``).

    Returns:
        The blobs' features (empty: none).
    """
    height, width = image_rgb.shape[:2]
    hsv = cv2.cvtColor(np.ascontiguousarray(image_rgb), cv2.COLOR_RGB2HSV)
    mask = cv2.inRange(hsv, (0, 0, cfg.value_min), (180, cfg.saturation_max, 255))
    if cfg.morph_kernel_px > 1:
        kernel = np.ones((cfg.morph_kernel_px, cfg.morph_kernel_px), np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    contours = sorted(contours, key=cv2.contourArea, reverse=True)[: 1 if largest_only else None]
    out = []
    for blob in contours:
        m = cv2.moments(blob)
        if m["m00"] < cfg.min_area_px:
            break
        _, (side_a, side_b), rect_angle = cv2.minAreaRect(blob)
        x, y, w, h = cv2.boundingRect(blob)
        on_border = x <= 0 or y <= 0 or x + w >= width or y + h >= height
        out.append(
            DieFeatures(
                m["m10"] / m["m00"],
                m["m01"] / m["m00"],
                m["m00"],
                float(fold_yaw_deg(rect_angle)),
                bool(on_border),
                fill=float(min(1.0, m["m00"] / max(side_a * side_b, 1e-9))),
                aspect=float(min(side_a, side_b) / max(side_a, side_b, 1e-9)),
                circularity=float(4.0 * np.pi * m["m00"] / max(cv2.arcLength(blob, True) ** 2, 1e-9)),
            )
        )
    return out
