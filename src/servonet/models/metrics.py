"""Errors of the network outputs: the direction of the linear part, the offset in mm."""

from __future__ import annotations

import torch

__all__ = ["linear_direction_angle_deg", "offset_error_mm"]


def linear_direction_angle_deg(pred: torch.Tensor, label: torch.Tensor, min_norm: float = 1e-6) -> torch.Tensor:
    """Angle between the predicted and the labelled linear direction, per sample.

    Args:
        pred: (B, 6) network outputs; columns 0–2 are the linear part.
        label: (B, 6) labels; the linear part is unit-norm or zero.
        min_norm: label rows whose linear part is shorter than this (zero labels:
            no motion, or a blank frame) have no direction and are left out.

    Returns:
        (N,) angles in degrees, N = number of labelled rows with a direction.
        A zero predicted linear part counts as 90°.
    """
    p, y = pred[:, :3].float(), label[:, :3].float()
    keep = y.norm(dim=1) > min_norm
    p, y = p[keep], y[keep]
    cos = (p * y).sum(dim=1) / (p.norm(dim=1) * y.norm(dim=1)).clamp_min(1e-12)
    return torch.rad2deg(torch.arccos(cos.clamp(-1.0, 1.0)))


def offset_error_mm(pred: torch.Tensor, label: torch.Tensor, scale_mm: float) -> torch.Tensor:
    """Euclidean error of the linear offset per sample, mm (offset head, :mod:`servonet.heads`).

    Args:
        pred: (B, 6) network outputs; columns 0–2 are the linear offset / ``scale_mm``.
        label: (B, 6) targets in the same units.
        scale_mm: the head's ``offset_scale_mm``.

    Returns:
        (B,) ``||pred[:, :3] - label[:, :3]|| * scale_mm``.
    """
    return (pred[:, :3].float() - label[:, :3].float()).norm(dim=1) * float(scale_mm)
