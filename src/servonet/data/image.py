"""PNG encode/decode and the network-input resize, shared by training and deployment.

:func:`preprocess_image` is the one resize the DataModule's cache applies;
anything feeding a trained network (the servo loop, exported policies) should
call it so train and deploy see identical pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

from servonet.errors import ConfigError, DatasetError

__all__ = ["PNG_FILTERS", "encode_png", "decode_png", "preprocess_image", "check_aspect"]

_ASPECT_TOL = 0.01


PNG_FILTERS = {
    "none": cv2.IMWRITE_PNG_FILTER_NONE,
    "sub": cv2.IMWRITE_PNG_FILTER_SUB,
    "up": cv2.IMWRITE_PNG_FILTER_UP,
    "avg": cv2.IMWRITE_PNG_FILTER_AVG,
    "paeth": cv2.IMWRITE_PNG_FILTER_PAETH,
    "all": cv2.IMWRITE_PNG_ALL_FILTERS,
}


def encode_png(image_rgb: np.ndarray, compression: int, png_filter: str = "all") -> bytes:
    """PNG bytes of an (H, W, 3) uint8 RGB image.

    Args:
        image_rgb: (H, W, 3) uint8 RGB.
        compression: zlib level 0–9.
        png_filter: PNG row filter, a key of :data:`PNG_FILTERS` (``all``: libpng's
            adaptive choice per row; ``none``: ~2.5x faster on sim frames at about
            the same size, measured in ``scripts/bench_collect.py``).

    Raises:
        ConfigError: unknown filter. DatasetError: encoding failed.
    """
    if png_filter not in PNG_FILTERS:
        raise ConfigError(f"png_filter={png_filter!r}: choose one of {sorted(PNG_FILTERS)}")
    params = [cv2.IMWRITE_PNG_COMPRESSION, int(compression), cv2.IMWRITE_PNG_FILTER, PNG_FILTERS[png_filter]]
    ok, buf = cv2.imencode(".png", cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR), params)
    if not ok:
        raise DatasetError(f"PNG encoding failed for an image of shape {image_rgb.shape}")
    return buf.tobytes()


def decode_png(data: bytes, where: str) -> np.ndarray:
    """(H, W, 3) uint8 RGB from PNG bytes.

    Args:
        data: the file's bytes.
        where: file (and row) named in the error message.

    Raises:
        DatasetError: the bytes do not decode to a 3-channel 8-bit image.
    """
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if bgr is None or bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.dtype != np.uint8:
        shape = None if bgr is None else (bgr.shape, bgr.dtype)
        raise DatasetError(f"{where}: does not decode to an 8-bit RGB image (got {shape}); recollect it")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def check_aspect(src_hw: tuple[int, int], dst_hw: tuple[int, int]) -> None:
    """Raises ConfigError unless ``dst_hw`` keeps the aspect ratio of ``src_hw`` (1 %)."""
    src = src_hw[1] / src_hw[0]
    dst = dst_hw[1] / dst_hw[0]
    if abs(dst / src - 1.0) > _ASPECT_TOL:
        raise ConfigError(
            f"image_hw={list(dst_hw)} changes the frames' aspect ratio {src_hw[1]}:{src_hw[0]} "
            f"(W/H {src:.4f} vs {dst:.4f}); pick an image_hw with the same W/H"
        )


def preprocess_image(image_rgb: np.ndarray, image_hw: tuple[int, int]) -> np.ndarray:
    """Resizes an RGB uint8 frame to the network input size (aspect must be kept).

    Args:
        image_rgb: (H, W, 3) uint8 RGB.
        image_hw: target ``(height, width)`` px.

    Returns:
        (image_hw[0], image_hw[1], 3) uint8 RGB (``cv2.INTER_AREA`` when shrinking,
        ``INTER_LINEAR`` when enlarging).
    """
    h, w = int(image_hw[0]), int(image_hw[1])
    check_aspect(image_rgb.shape[:2], (h, w))
    if image_rgb.shape[:2] == (h, w):
        return np.ascontiguousarray(image_rgb)
    interp = cv2.INTER_AREA if h < image_rgb.shape[0] else cv2.INTER_LINEAR
    return cv2.resize(image_rgb, (w, h), interpolation=interp)
