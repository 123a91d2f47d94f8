"""The rotations the loop commands beside a policy's (issue 12): the working orientation held.

The grid scans turn the tool about base z at most (``grid.yaw_range_deg``), so a policy never
says anything about the x and y rotations, and one trained without rotation nothing about any.
The loop commands those rotations from FK instead: back to the working orientation (the TCP's
orientation at the episode's first tick), at rate ``control.hold_orientation_gain_per_s``. Without
it the damped inverse's error drifts the orientation open loop: measured on the sim with an
oracle offset predictor from [255, 0, 190] (``tests/test_control_yaw.py``), the camera ended
tilted 0.19° after a plain descent and 3.0° after one that also turned 23° at the 30 deg/s cap;
held at 5/s: at most 0.06° and 1.65° on the way, 0.0002° at the end. A zero twist (no target,
no motion) stays zero.
"""

from __future__ import annotations

import numpy as np

from servonet.kinematics import rotation_from_vector_deg, rotation_vector_deg, yaw_deg

__all__ = ["OrientationHold"]


class OrientationHold:
    """Adds the rotation back to the working orientation to a policy's twist.

    Args:
        gain_per_s: K_hold, 1/s: an orientation error decays as exp(-K_hold t); 0 disables.
    """

    def __init__(self, gain_per_s: float):
        self.gain_per_s = float(gain_per_s)
        self.reset()

    def reset(self) -> None:
        """Forgets the working orientation (the next :meth:`observe` sets it)."""
        self.working: np.ndarray | None = None

    def observe(self, rot: np.ndarray) -> None:
        """The TCP's (3, 3) orientation this tick; the first one after a reset is the working orientation."""
        if self.working is None:
            self.working = np.asarray(rot, dtype=float).copy()

    def correct(self, twist: np.ndarray, rot: np.ndarray, yaw: bool) -> np.ndarray:
        """(6,) ``twist`` ``[mm/s, deg/s]`` with the held rotations added.

        Args:
            twist: the policy's twist (its angular part: 0, or the yaw rate about base z).
            rot: (3, 3) the TCP's orientation now (FK).
            yaw: the policy servoes the yaw: hold the tilt only (x, y); else the yaw too.
        """
        t = np.asarray(twist, dtype=float)
        if self.gain_per_s == 0 or self.working is None or not np.any(t):
            return t
        r = np.asarray(rot, dtype=float)
        desired = self.working
        if yaw:  # keep the yaw the policy reached, hold the tilt
            desired = rotation_from_vector_deg([0.0, 0.0, yaw_deg(r, self.working)]) @ self.working
        error = rotation_vector_deg(desired @ r.T)  # base frame, deg
        if yaw:
            error[2] = 0.0
        return np.concatenate([t[:3], t[3:] + self.gain_per_s * error])
