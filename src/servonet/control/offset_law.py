"""The offset head's proportional law (issue 12): predicted offset -> base-frame twist.

``v = K * (offset - aim)`` with ``aim = [0, 0, aim_below_mm]`` below the arrival pose,
linear and angular speeds each capped (direction kept): the cap far away, then
exponential convergence with rate K, as IBVS; the loop's DLS and safety supervisor
follow as for every twist. A prediction that places the arrival much nearer than FK
says it is (a blank table predicts ~0 anywhere) holds the arm still.
"""

from __future__ import annotations

import numpy as np

from servonet.control.config import OffsetLawConfig

__all__ = ["offset_twist", "cap_norm"]


def cap_norm(vec: np.ndarray, limit: float) -> np.ndarray:
    """``vec`` scaled down to norm ``limit`` when longer (direction kept)."""
    norm = float(np.linalg.norm(vec))
    return vec * (limit / norm) if norm > limit else vec


def offset_twist(offset: np.ndarray, height_mm: float, cfg: OffsetLawConfig) -> np.ndarray:
    """The commanded twist for a predicted offset.

    Args:
        offset: (6,) predicted offset to the arrival pose, base frame ``[mm, deg]``
            (linear offset, rotation vector).
        height_mm: the TCP's height above z_a from FK, mm.
        cfg: the law's settings.

    Returns:
        (6,) twist ``[mm/s, deg/s]``; zeros when the presence gate holds the arm.
    """
    off = np.nan_to_num(np.asarray(offset, dtype=float))
    if cfg.presence_fraction > 0 and height_mm > cfg.presence_above_mm and -off[2] < cfg.presence_fraction * height_mm:
        return np.zeros(6)  # the image does not show the target this far below: no target, no motion
    aim = off[:3] - np.array([0.0, 0.0, cfg.aim_below_mm])
    linear = cap_norm(cfg.gain_per_s * aim, cfg.max_linear_mm_s)
    angular = cap_norm(cfg.gain_per_s * off[3:], cfg.max_angular_deg_s)
    return np.concatenate([linear, angular])
