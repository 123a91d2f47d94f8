"""Procedural table-top textures: a base pattern plus specks and scratches.

Each texture is greyscale-ish RGB (uint8), bright on average (about 0.7 of
full scale) so the material's tint sets the table's colour and brightness.
Smooth noise is band-limited in the Fourier domain, so it tiles without a seam
(the texture repeats every ``texture_mm`` over the table).
"""

from __future__ import annotations

import cv2
import numpy as np

from servonet.errors import ConfigError
from servonet.sim.variation_config import TABLE_PATTERNS

__all__ = ["table_texture"]


def _smooth_noise(rng: np.random.Generator, px: int, period_px: float) -> np.ndarray:
    """Seamless noise (px, px) with features of about ``period_px``, zero mean, unit std."""
    white = rng.standard_normal((px, px)).astype(np.float32)
    f = np.fft.fftfreq(px).astype(np.float32)
    radius2 = f[:, None] ** 2 + f[None, :] ** 2
    spectrum = np.fft.fft2(white) * np.exp(-radius2 * (period_px / 2.0) ** 2)
    out = np.real(np.fft.ifft2(spectrum)).astype(np.float32)
    return (out - out.mean()) / max(float(out.std()), 1e-6)


def _pattern(pattern: str, rng: np.random.Generator, px: int, mm_per_px: float) -> np.ndarray:
    """Base pattern (px, px) float32 in about [0, 1]."""
    yy, xx = np.mgrid[0:px, 0:px].astype(np.float32)
    grain = 0.03 * rng.standard_normal((px, px)).astype(np.float32)
    if pattern == "flat":
        return 0.72 + grain
    if pattern == "checker":
        n = int(rng.choice([8, 10, 12, 16, 20, 24]))  # squares per texture side (tiles seamlessly)
        cell = px / n
        contrast = float(rng.uniform(0.08, 0.3))
        board = ((xx // cell + yy // cell) % 2).astype(np.float32)
        return 0.7 + contrast * (board - 0.5) + grain
    if pattern == "wood":
        planks = int(rng.choice([2, 3, 4, 5]))
        warp = _smooth_noise(rng, px, px / 6.0) * float(rng.uniform(4.0, 12.0))
        rings = np.sin(2.0 * np.pi * (yy + warp) * mm_per_px / float(rng.uniform(3.0, 9.0)))
        plank_px = px / planks
        seams = (np.abs((yy % plank_px) - plank_px / 2.0) > plank_px / 2.0 - max(1.0, 0.6 / mm_per_px)).astype(
            np.float32
        )
        base = 0.7 + 0.08 * rings + 0.05 * _smooth_noise(rng, px, px / 20.0)
        return base - 0.25 * seams + grain
    if pattern == "granite":
        coarse = _smooth_noise(rng, px, 6.0 / mm_per_px)
        fine = _smooth_noise(rng, px, 1.5 / mm_per_px)
        return 0.68 + 0.07 * coarse + 0.06 * fine + 2 * grain
    if pattern == "linen":
        period = float(rng.uniform(0.8, 2.0)) / mm_per_px
        n = max(2, round(px / period))  # whole threads per texture: seamless
        weave = np.sin(2.0 * np.pi * xx * n / px) * np.sin(2.0 * np.pi * yy * n / px)
        return 0.7 + 0.06 * weave + 0.04 * _smooth_noise(rng, px, px / 12.0) + grain
    if pattern == "blotches":
        stains = _smooth_noise(rng, px, float(rng.uniform(15.0, 40.0)) / mm_per_px)
        return 0.7 + 0.12 * np.tanh(stains) + grain
    raise ConfigError(f"table pattern {pattern!r} is not one of {list(TABLE_PATTERNS)}")


def _marks(grey: np.ndarray, rng: np.random.Generator, mm_per_px: float, specks: int, scratches: int) -> None:
    """Draws specks (dots 0.2-0.8 mm in radius) and scratches (thin polylines 5-60 mm) into ``grey`` in place."""
    px = grey.shape[0]
    for _ in range(specks):
        centre = (int(rng.integers(px)), int(rng.integers(px)))
        radius = max(1, round(float(rng.uniform(0.2, 0.8)) / mm_per_px))
        level = float(rng.choice([rng.uniform(0.05, 0.35), rng.uniform(0.85, 1.0)]))
        cv2.circle(grey, centre, radius, level, thickness=-1, lineType=cv2.LINE_AA)
    for _ in range(scratches):
        length_px = float(rng.uniform(5.0, 60.0)) / mm_per_px
        start = rng.uniform(0, px, 2)
        heading = float(rng.uniform(0.0, 2.0 * np.pi))
        points = [start]
        for _ in range(3):  # a slightly bent line
            heading += float(rng.normal(0.0, 0.15))
            points.append(points[-1] + length_px / 3.0 * np.array([np.cos(heading), np.sin(heading)]))
        level = float(rng.uniform(0.8, 1.0)) if rng.random() < 0.7 else float(rng.uniform(0.2, 0.4))
        cv2.polylines(
            grey, [np.round(np.array(points)).astype(np.int32)], False, level, thickness=1, lineType=cv2.LINE_AA
        )


def table_texture(
    pattern: str,
    px: int,
    texture_mm: float,
    specks_per_dm2: float,
    scratches_per_dm2: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """One table texture.

    Args:
        pattern: one of :data:`servonet.sim.variation_config.TABLE_PATTERNS`.
        px: side length, px.
        texture_mm: table length the texture covers, mm.
        specks_per_dm2: speck density, per square decimetre.
        scratches_per_dm2: scratch density, per square decimetre.
        rng: generator (seeded by the caller).

    Returns:
        (px, px, 3) uint8 RGB; a faint warm/cool cast per texture, the rest greyscale.
    """
    mm_per_px = texture_mm / px
    grey = _pattern(pattern, rng, px, mm_per_px).astype(np.float32)
    area_dm2 = (texture_mm / 100.0) ** 2
    _marks(grey, rng, mm_per_px, round(specks_per_dm2 * area_dm2), round(scratches_per_dm2 * area_dm2))
    cast = 1.0 + rng.uniform(-0.04, 0.04, 3).astype(np.float32)
    rgb = np.clip(grey[..., None] * cast * 255.0, 0, 255)
    return np.ascontiguousarray(rgb.astype(np.uint8))
