"""The tilt held while a policy turns the tool (issue 12): the working orientation's x and y rotations.

The grid scans turn the tool about base z at most (``grid.yaw_range_deg``), so a policy never
says anything about the x and y rotations. While a policy trained with rotation turns the yaw, the
loop commands those two from FK: back to the working orientation (the TCP's orientation at the
episode's first tick, turned by the yaw reached), at rate ``control.hold_orientation_gain_per_s``;
the same while ``control.image_yaw`` turns the tool (:mod:`servonet.control.image_yaw`).
Without it the damped inverse leaves the camera tilted: measured on the sim with an oracle offset
predictor from [255, 0, 190] (``tests/test_control_yaw.py``), 3.0° after a descent that turned 23°
at the 30 deg/s cap; held at 5/s: at most 1.65° on the way, 0.0002° at the end.

A policy without rotation in its data commands no rotation and is not held: with the demo's
policies (51 unseen placements of the demo's evaluation) holding at 5/s moved the final error from
0.166 / 0.341 mm (median / p95) to 0.203 / 0.429 mm and `vary_clutter`'s p95 (6 placements) from
0.474 to 0.557 mm, for a drift of 0.54 / 0.81° in yaw and ~0.2° in tilt it would have removed. A zero
twist (no target, no motion) stays zero.
"""

from __future__ import annotations

import numpy as np

from servonet.kinematics import rotation_from_vector_deg, rotation_vector_deg, yaw_deg

__all__ = ["OrientationHold"]


class OrientationHold:
    """Adds the rotation back to the working tilt to a turning policy's twist.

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

    def yaw_deg(self, rot: np.ndarray) -> float:
        """The TCP's yaw about base z from the working orientation, deg (0 before it is known)."""
        return 0.0 if self.working is None else yaw_deg(np.asarray(rot, dtype=float), self.working)

    def correct(self, twist: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """(6,) ``twist`` ``[mm/s, deg/s]`` of a turning policy with the held tilt added.

        Args:
            twist: the policy's twist (its angular part: the yaw rate about base z).
            rot: (3, 3) the TCP's orientation now (FK).
        """
        t = np.asarray(twist, dtype=float)
        if self.gain_per_s == 0 or self.working is None or not np.any(t):
            return t
        r = np.asarray(rot, dtype=float)
        desired = rotation_from_vector_deg([0.0, 0.0, yaw_deg(r, self.working)]) @ self.working  # the yaw kept
        error = rotation_vector_deg(desired @ r.T)  # base frame, deg
        error[2] = 0.0
        return np.concatenate([t[:3], t[3:] + self.gain_per_s * error])
