"""The mount correction: an image shift that undoes an unknown endoscope mount.

A camera tilted by a small angle moves the whole image by a nearly depth-independent
amount; a lens offset sideways moves the image of the die plane by ``f d / Z`` (Z: the
die plane's depth). So, with the TCP over the die, the die's image differs from the
reference view (:class:`~servonet.vision.reference.ReferenceView`) by

    shift(Z) = a + b / Z          (per image axis, px; Z in mm)

and shifting every frame by ``shift(Z)`` at the current depth shows the network the
image it was trained on. ``Z`` is the die plane's depth below the lens, taken as the
TCP height above the table plus ``depth_offset_mm`` (measured by the calibration from
the die's area at several heights, so no camera model is assumed). Fitted by
:func:`fit_mount_correction` from the calibration views (:mod:`servonet.evaluation.mount_calibration`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np

from servonet.errors import ConfigError, PolicyError

__all__ = ["MountCorrection", "depth_offset_mm", "fit_mount_correction"]

FORMAT = "servonet-mount-correction/1"


@dataclass(frozen=True)
class MountCorrection:
    """``shift(z) = a + b / (z + depth_offset_mm)`` px, added to every frame at TCP height z (mm).

    Attributes:
        a_px: (2,) depth-independent shift ``(u, v)`` (tilt), px.
        b_px_mm: (2,) shift times depth ``(u, v)`` (lens offset), px·mm.
        depth_offset_mm: the die plane's depth below the lens minus the TCP height z, mm.
        heights_mm: TCP heights of the calibration views, mm.
        residual_px: largest distance of a calibration view's corrected die image from the reference, px.
        image_hw: frame size ``(H, W)`` the correction was measured on, px.
    """

    a_px: tuple[float, float]
    b_px_mm: tuple[float, float]
    depth_offset_mm: float
    heights_mm: tuple[float, ...]
    residual_px: float
    image_hw: tuple[int, int]

    def shift_px(self, z_mm: float) -> np.ndarray:
        """(2,) the image shift ``(du, dv)`` at TCP height ``z_mm``, px."""
        depth = max(float(z_mm) + self.depth_offset_mm, 1.0)
        return np.asarray(self.a_px) + np.asarray(self.b_px_mm) / depth

    def apply(self, image: np.ndarray, z_mm: float) -> np.ndarray:
        """``image`` shifted by :meth:`shift_px` (sub-pixel, bilinear, edges replicated); (H, W, 3) uint8."""
        du, dv = self.shift_px(z_mm)
        m = np.array([[1.0, 0.0, du], [0.0, 1.0, dv]])
        h, w = image.shape[:2]
        return cv2.warpAffine(image, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def check_camera(self, size_hw: tuple[int, int], where: str) -> None:
        """Raises ConfigError unless frames of ``size_hw`` are the size the correction was measured on."""
        if tuple(int(v) for v in size_hw) != tuple(self.image_hw):
            raise ConfigError(
                f"{where}: measured on {self.image_hw[1]}x{self.image_hw[0]} frames, the camera gives "
                f"{size_hw[1]}x{size_hw[0]}; run servonet-calibrate with this camera"
            )

    def save(self, path: str | Path) -> None:
        """Writes the correction as JSON (units in the keys)."""
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps({"format": FORMAT, **asdict(self)}, indent=2))

    @classmethod
    def load(cls, path: str | Path) -> MountCorrection:
        """Reads :meth:`save`'s file.

        Raises:
            ConfigError: no such file, or not a mount correction.
        """
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"mount correction {p}: no such file; run servonet-calibrate out={p} first")
        try:
            data = json.loads(p.read_text())
            if data.get("format") != FORMAT:
                raise ValueError(f"format {data.get('format')!r}, expected {FORMAT!r}")
            return cls(
                a_px=(float(data["a_px"][0]), float(data["a_px"][1])),
                b_px_mm=(float(data["b_px_mm"][0]), float(data["b_px_mm"][1])),
                depth_offset_mm=float(data["depth_offset_mm"]),
                heights_mm=tuple(float(h) for h in data["heights_mm"]),
                residual_px=float(data["residual_px"]),
                image_hw=(int(data["image_hw"][0]), int(data["image_hw"][1])),
            )
        except (ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
            raise ConfigError(f"mount correction {p}: not a servonet-calibrate file ({exc}); recalibrate") from None


def depth_offset_mm(heights_mm: np.ndarray, areas_px: np.ndarray) -> float:
    """The die plane's depth below the lens minus the TCP height, from the die's area at several heights, mm.

    The blob's linear size goes as ``1 / depth``, so ``1 / sqrt(area)`` is linear in the
    TCP height z, ``∝ z + offset``: the line's intercept over its slope.

    Raises:
        PolicyError: the die did not shrink as the TCP rose.
    """
    z = np.asarray(heights_mm, dtype=float)
    slope, intercept = np.polyfit(z, 1.0 / np.sqrt(np.asarray(areas_px, dtype=float)), 1)
    if not slope > 0:
        raise PolicyError(f"mount calibration: the die's area {list(areas_px)} did not shrink over heights {list(z)}")
    return float(intercept / slope)


def fit_mount_correction(
    heights_mm: np.ndarray,
    measured_uv_px: np.ndarray,
    reference_uv_px: np.ndarray,
    depth_offset: float,
    image_hw: tuple[int, int],
) -> MountCorrection:
    """Least-squares ``reference - measured = a + b / (z + depth_offset)`` per image axis.

    Args:
        heights_mm: (K,) TCP heights of the views, K >= 2, mm.
        measured_uv_px: (K, 2) the die's centroid seen on the rig, px.
        reference_uv_px: (K, 2) the reference view's centroid at the same heights, px.
        depth_offset: see :attr:`MountCorrection.depth_offset_mm`, mm.
        image_hw: frame size ``(H, W)``, px.
    """
    z = np.asarray(heights_mm, dtype=float)
    shift = np.asarray(reference_uv_px, dtype=float) - np.asarray(measured_uv_px, dtype=float)
    design = np.column_stack([np.ones(len(z)), 1.0 / (z + depth_offset)])
    coef, *_ = np.linalg.lstsq(design, shift, rcond=None)
    residual = float(np.linalg.norm(design @ coef - shift, axis=1).max())
    return MountCorrection(
        a_px=(float(coef[0, 0]), float(coef[0, 1])),
        b_px_mm=(float(coef[1, 0]), float(coef[1, 1])),
        depth_offset_mm=float(depth_offset),
        heights_mm=tuple(float(h) for h in z),
        residual_px=residual,
        image_hw=(int(image_hw[0]), int(image_hw[1])),
    )
