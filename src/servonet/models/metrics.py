"""Direction errors of predicted task velocities."""

from __future__ import annotations

import torch

__all__ = ["linear_direction_angle_deg"]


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
