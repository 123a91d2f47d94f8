"""The endoscope's sensor on a rendered frame: optics blur, exposure/gain, noise, MJPEG.

Applied in that order (light through the lens, then the sensor, then the USB
stream's compression). Noise is Gaussian in grey levels, drawn by OpenCV's
generator reseeded per frame from the caller's numpy generator (deterministic,
~4x cheaper than numpy's normal at 640x480). MJPEG is a real JPEG encode and
decode (OpenCV/libjpeg, 4:2:0 chroma subsampling as USB cameras stream).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from servonet.errors import SimError

__all__ = ["SensorEffects", "apply_sensor", "jpeg_roundtrip"]


@dataclass(frozen=True)
class SensorEffects:
    """What the sensor does to a frame.

    Attributes:
        blur_sigma_px: Gaussian blur sigma, px (0 = sharp).
        gain: exposure/gain factor on the pixel values (clipped at 255).
        noise_std: Gaussian noise std, grey levels (0 = none).
        jpeg_quality: MJPEG quality 1-100, or None for raw frames.
    """

    blur_sigma_px: float = 0.0
    gain: float = 1.0
    noise_std: float = 0.0
    jpeg_quality: int | None = None

    @property
    def identity(self) -> bool:
        """True when the frame passes unchanged."""
        return self.blur_sigma_px <= 0 and self.gain == 1.0 and self.noise_std <= 0 and self.jpeg_quality is None


def jpeg_roundtrip(image_rgb: np.ndarray, quality: int) -> np.ndarray:
    """The frame as it arrives through an MJPEG stream at ``quality`` (RGB uint8 in and out)."""
    if not 1 <= int(quality) <= 100:
        raise SimError(f"JPEG quality must be 1-100, got {quality}")
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise SimError("JPEG encoding of a rendered frame failed")
    decoded = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    if decoded is None:
        raise SimError("JPEG decoding of an encoded frame failed")
    return cv2.cvtColor(decoded, cv2.COLOR_BGR2RGB)


def apply_sensor(image: np.ndarray, effects: SensorEffects, rng: np.random.Generator) -> np.ndarray:
    """The frame after the sensor.

    Args:
        image: (H, W, 3) uint8 RGB render.
        effects: what to apply.
        rng: per-camera generator; one integer is drawn per noisy frame.

    Returns:
        (H, W, 3) uint8 RGB (``image`` itself when ``effects.identity``).
    """
    if effects.identity:
        return image
    out = image
    if effects.blur_sigma_px > 0:
        out = cv2.GaussianBlur(out, (0, 0), effects.blur_sigma_px)
    if effects.gain != 1.0 or effects.noise_std > 0:
        values = out.astype(np.float32)
        if effects.gain != 1.0:
            values *= np.float32(effects.gain)
        if effects.noise_std > 0:
            noise = np.empty((values.shape[0], values[0].size), np.float32)  # one channel: randn fills it all
            cv2.setRNGSeed(int(rng.integers(2**31 - 1)))
            cv2.randn(noise, np.zeros(1), np.full(1, float(effects.noise_std)))  # scalar mean, std
            values += noise.reshape(values.shape)
        values += np.float32(0.5)  # round to nearest on the cast below
        np.clip(values, 0.0, 255.0, out=values)
        out = values.astype(np.uint8)
    if effects.jpeg_quality is not None:
        out = jpeg_roundtrip(out, effects.jpeg_quality)
    return out
