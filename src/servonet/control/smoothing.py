"""First-order EMA on joint-rate commands (thesis §4.4, eq. 4.10)."""

from __future__ import annotations

import numpy as np

from servonet.errors import ConfigError

__all__ = ["EmaFilter"]


class EmaFilter:
    """``y_k = (1 - alpha) y_{k-1} + alpha x_k``, starting from zero.

    Saturation happens before this filter, so a convex combination of
    commands within the limits stays within the limits.

    Args:
        alpha: smoothing coefficient in (0, 1] (1 = no smoothing).
        size: length of the filtered vector.
    """

    def __init__(self, alpha: float, size: int = 6):
        if not 0.0 < alpha <= 1.0:
            raise ConfigError(f"control.ema_alpha must be in (0, 1], got {alpha}")
        self.alpha = alpha
        self.state = np.zeros(size)

    def reset(self) -> None:
        """Back to zero (after a halt, so the next command ramps from rest)."""
        self.state = np.zeros_like(self.state)

    def update(self, x: np.ndarray) -> np.ndarray:
        """Filters one sample; returns the new state (a copy)."""
        self.state = (1.0 - self.alpha) * self.state + self.alpha * np.asarray(x, dtype=float)
        return self.state.copy()
