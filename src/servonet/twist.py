"""Normalization and speed caps of task-space twists (thesis §4.1.1 step 6 and §4.3).

The linear and angular parts are normalized separately to unit length, or set
to zero when their norm is at or below a threshold. Dataset labels and the
controller's ``renormalize`` step use this one function. :func:`clip_twist` caps
each part's speed, direction kept (the admittance branch, the offset law).
"""

from __future__ import annotations

import numpy as np

from servonet.errors import KinematicsError

__all__ = ["clip_norm", "clip_twist", "normalize_twist"]


def clip_norm(vec: np.ndarray, max_norm: float) -> np.ndarray:
    """Scales ``vec`` down to ``max_norm`` when longer (direction kept)."""
    n = float(np.linalg.norm(vec))
    return vec if n <= max_norm else vec * (max_norm / n)


def clip_twist(twist: np.ndarray, max_linear: float, max_angular: float) -> np.ndarray:
    """(6,) twist with its linear part capped at ``max_linear`` and its angular part at ``max_angular``."""
    t = np.asarray(twist, dtype=float)
    return np.concatenate([clip_norm(t[:3], max_linear), clip_norm(t[3:], max_angular)])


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
