"""Typed settings of the die detector (no OpenCV import: read by every CLI's schema registration)."""

from __future__ import annotations

from dataclasses import dataclass

from servonet.validation import check_range

__all__ = ["DieDetectConfig"]


@dataclass
class DieDetectConfig:
    """OpenCV die detection: bright, unsaturated pixels, largest blob, holes filled.

    Attributes:
        value_min: HSV V threshold of die pixels (0–255).
        saturation_max: HSV S upper bound of die pixels (0–255).
        min_area_px: smallest blob counted as the die, px (smaller: no target).
        morph_kernel_px: opening kernel removing speckle, px (odd, 1 = none).
    """

    value_min: int = 170
    saturation_max: int = 60
    min_area_px: int = 30
    morph_kernel_px: int = 3

    def __post_init__(self) -> None:
        check_range(self, "value_min", 0, 255)
        check_range(self, "saturation_max", 0, 255)
        check_range(self, "min_area_px", 1, None)
        check_range(self, "morph_kernel_px", 1, 99)
