"""Photometric and small geometric augmentation of one training image (thesis ch. 7).

Labels are left unchanged: the perturbations are small enough not to change
which way the arm should move.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from servonet.data.config import AugmentConfig

__all__ = ["augment_image"]


def _blur(image: torch.Tensor, sigma_px: float) -> torch.Tensor:
    """Separable Gaussian blur of a (3, H, W) image (edges replicated); sigma < 0.1 px: unchanged."""
    if sigma_px < 0.1:
        return image
    radius = max(1, math.ceil(3.0 * sigma_px))
    x = torch.arange(-radius, radius + 1, dtype=image.dtype)
    kernel = torch.exp(-0.5 * (x / sigma_px) ** 2)
    kernel = kernel / kernel.sum()
    padded = F.pad(image[None], (radius, radius, radius, radius), mode="replicate")
    rows = F.conv2d(padded, kernel.view(1, 1, 1, -1).repeat(3, 1, 1, 1), groups=3)
    return F.conv2d(rows, kernel.view(1, 1, -1, 1).repeat(3, 1, 1, 1), groups=3)[0]


def augment_image(image: torch.Tensor, cfg: AugmentConfig, generator: torch.Generator | None = None) -> torch.Tensor:
    """Randomly perturbed copy of one image.

    Args:
        image: (3, H, W) float32 in [0, 1].
        cfg: ranges (see :class:`AugmentConfig`); ``enabled`` is not consulted here.
        generator: torch RNG (None = torch's global one, seeded per DataLoader worker).

    Returns:
        (3, H, W) float32 in [0, 1]: contrast ``c ~ U(1±contrast)`` about the
        mean, brightness offset ``b ~ U(±brightness)``, per-channel gains
        ``U(1±colour_jitter)``, a Gaussian blur of sigma ``U(0, blur_sigma_px)``,
        an integer shift of at most ``shift_px`` in each axis (edges replicated),
        Gaussian noise of std ``noise_std``, then clamped.
    """

    def uniform(half_width: float) -> float:
        return float((torch.rand((), generator=generator) * 2.0 - 1.0) * half_width)

    out = image
    if cfg.contrast > 0:
        mean = out.mean()
        out = (out - mean) * (1.0 + uniform(cfg.contrast)) + mean
    if cfg.brightness > 0:
        out = out + uniform(cfg.brightness)
    if cfg.colour_jitter > 0:
        gains = 1.0 + (torch.rand((3, 1, 1), generator=generator) * 2.0 - 1.0) * cfg.colour_jitter
        out = out * gains
    if cfg.blur_sigma_px > 0:
        out = _blur(out, float(torch.rand((), generator=generator)) * cfg.blur_sigma_px)
    if cfg.shift_px > 0:
        s = int(cfg.shift_px)
        dy, dx = (int(v) for v in torch.randint(-s, s + 1, (2,), generator=generator))
        h, w = out.shape[-2:]
        padded = F.pad(out[None], (s, s, s, s), mode="replicate")[0]
        out = padded[:, s + dy : s + dy + h, s + dx : s + dx + w]
    if cfg.noise_std > 0:
        out = out + torch.randn(out.shape, generator=generator) * cfg.noise_std
    return out.clamp(0.0, 1.0).contiguous()
