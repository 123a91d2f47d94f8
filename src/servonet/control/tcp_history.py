"""Where the tool was when a frame was taken: FK's TCP position and yaw over the last ticks.

A USB endoscope delivers each frame some camera periods after it was taken (1-3 at 30 fps),
so what the frame shows is relative to the pose the tool had then, not now. The loop records
every tick's FK and reads the pose at a frame's capture time back, interpolated between ticks
(:mod:`servonet.control.image_yaw`, :mod:`servonet.control.image_xy`).
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["TcpHistory"]

_TICKS = 32  # >= the safety's stale-frame limit (4 periods): an older frame never drives


class TcpHistory:
    """FK's ``(x, y, z, yaw)`` of the last ticks, by rig time."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forgets every tick."""
        self._times_s: deque[float] = deque(maxlen=_TICKS)
        self._poses: deque[np.ndarray] = deque(maxlen=_TICKS)

    def observe(self, now_s: float, xyz_mm: np.ndarray, yaw_deg: float) -> None:
        """Records this tick.

        Args:
            now_s: rig time, s.
            xyz_mm: (3,) TCP position, base frame, mm.
            yaw_deg: the tool's yaw from the working orientation, deg.
        """
        self._times_s.append(float(now_s))
        self._poses.append(np.r_[np.asarray(xyz_mm, dtype=float)[:3], float(yaw_deg)])

    def at(self, t_s: float) -> np.ndarray:
        """(4,) ``(x, y, z, yaw)`` (mm, deg) at rig time ``t_s`` (s).

        Interpolated between the ticks seen, clamped to the first and last.

        Raises:
            ValueError: no tick observed yet.
        """
        if not self._poses:
            raise ValueError("TcpHistory.at: no tick observed yet")
        times, poses = np.asarray(self._times_s), np.asarray(self._poses)
        return np.array([np.interp(t_s, times, poses[:, k]) for k in range(4)])
