"""Normalization of task-space twists (thesis §4.1.1 step 6 and §4.3).

The linear and angular parts are normalized separately to unit length, or set
to zero when their norm is at or below a threshold. Dataset labels and the
controller's ``renormalize`` step use this one function.
"""

from __future__ import annotations

import numpy as np

from servonet.errors import KinematicsError

__all__ = ["normalize_twist"]


def normalize_twist(twist: np.ndarray, eta_linear: float, eta_angular: float) -> np.ndarray:
    """Unit linear and angular directions of a twist, zero below the thresholds.

    Args:
        twist: (..., 6) ``[vx, vy, vz, wx, wy, wz]`` in any consistent units
            (GetRtCartVel: mm/s and deg/s).
        eta_linear: eta_1, threshold on ``||v||`` in the linear part's units.
        eta_angular: eta_2, threshold on ``||w||`` in the angular part's units.

    Returns:
        (..., 6) array: each part is ``part / ||part||`` where
        ``||part|| > eta``, else zeros.
    """
    t = np.asarray(twist, dtype=float)
    if t.shape[-1] != 6:
        raise KinematicsError(f"twist must end in 6 components, got shape {t.shape}")
    out = np.zeros_like(t)
    for sl, eta in ((slice(0, 3), eta_linear), (slice(3, 6), eta_angular)):
        part = t[..., sl]
        norm = np.linalg.norm(part, axis=-1, keepdims=True)
        keep = norm > eta
        out[..., sl] = np.where(keep, part / np.where(keep, norm, 1.0), 0.0)
    return out
