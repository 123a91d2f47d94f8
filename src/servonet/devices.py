"""What the rest of servonet drives: Robot, Camera, ForceSensor and Clock.

These are the only interfaces above the device boundary. The simulated world
(:mod:`servonet.sim`) and the hardware adapters (:mod:`servonet.hardware`)
implement them; collection, the servo loop and evaluation never know which
world they are in.

Units at this boundary are the Meca500's: mm, deg, mm/s, deg/s; poses are
``[x, y, z, alpha, beta, gamma]`` with Mecademic's mobile XYZ Euler angles;
forces in N, torques in N*m, times in s on the device's clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = [
    "SETTING_RANGES",
    "TCP_ANGULAR_SPEED_LIMIT_DEG_S",
    "TCP_SPEED_LIMIT_MM_S",
    "Camera",
    "Clock",
    "ForceSensor",
    "Frame",
    "Robot",
    "WallClock",
    "Wrench",
]

TCP_SPEED_LIMIT_MM_S = 1000.0
"""The Meca500's Cartesian linear speed limit, mm/s: MoveLinVelWrf/Trf take each component in
[-1000, 1000] mm/s (Meca500 programming manual, firmware 9.2, sections 2.1.10-2.1.11)."""
TCP_ANGULAR_SPEED_LIMIT_DEG_S = 300.0
"""The Meca500's Cartesian angular speed limit, deg/s ([-300, 300] deg/s, same sections)."""
SETTING_RANGES: dict[str, tuple[float, float]] = {
    "SetVelTimeout": (0.001, 1.0),  # s
    "SetJointVelLimit": (0.001, 100.0),  # % of the Table 3.1 joint speeds (R3)
    "SetCartLinVel": (0.001, TCP_SPEED_LIMIT_MM_S),  # mm/s
    "SetCartAngVel": (0.001, TCP_ANGULAR_SPEED_LIMIT_DEG_S),  # deg/s
    "SetMonitoringInterval": (0.001, 1.0),  # s
}
"""``[lo, hi]`` each Meca500 setting accepts: the controller refuses anything else with [1003]."""


@dataclass(frozen=True)
class Frame:
    """One camera image.

    Attributes:
        image: (H, W, 3) uint8 RGB.
        t_s: capture time on the device's clock, s.
        index: running frame counter of the camera (0, 1, ...).
    """

    image: np.ndarray
    t_s: float
    index: int


@dataclass(frozen=True)
class Wrench:
    """One force/torque reading in the sensor frame.

    Attributes:
        force_n: (3,) force, N.
        torque_nm: (3,) torque, N*m.
        t_s: measurement time on the device's clock, s.
    """

    force_n: np.ndarray
    torque_nm: np.ndarray
    t_s: float

    def as_vector(self) -> np.ndarray:
        """(6,) ``[fx, fy, fz (N), tx, ty, tz (N*m)]``."""
        return np.concatenate([self.force_n, self.torque_nm])


@runtime_checkable
class Clock(Protocol):
    """Time source. A simulated clock advances the world when it sleeps."""

    def now(self) -> float:
        """Current time, s."""
        ...

    def sleep(self, duration_s: float) -> None:
        """Lets ``duration_s`` seconds pass (wall time or simulated time)."""
        ...


@runtime_checkable
class Robot(Protocol):
    """A Meca500-like arm, in Meca500 units.

    Motion commands (``move_pose``, ``move_lin``) are queued and return at once,
    like the Meca500's; ``wait_idle`` blocks until the queue is done.
    ``move_joints_vel`` replaces any running motion and lasts until the
    velocity timeout expires without a new command.
    """

    def activate_and_home(self) -> None:
        """Activates the arm and homes it (no-op when already homed)."""
        ...

    def set_vel_timeout(self, timeout_s: float) -> None:
        """Velocity-mode watchdog: no command within ``timeout_s`` -> decelerate to 0."""
        ...

    def set_joint_vel_limit(self, percent: float) -> None:
        """Scales the joint speed limits (Table 3.1) to ``percent`` of nominal."""
        ...

    def set_cart_lin_vel(self, speed_mm_s: float) -> None:
        """Linear TCP speed used by ``move_lin``, mm/s."""
        ...

    def move_pose(self, pose: np.ndarray) -> None:
        """Queues a joint-interpolated move to a TCP pose (mm, deg)."""
        ...

    def move_lin(self, pose: np.ndarray) -> None:
        """Queues a straight-line Cartesian move to a TCP pose (mm, deg)."""
        ...

    def move_joints_vel(self, qdot_deg_s: np.ndarray) -> None:
        """Commands joint velocities, deg/s (6,)."""
        ...

    def wait_idle(self, timeout_s: float) -> None:
        """Blocks until every queued motion has finished; raises on timeout."""
        ...

    def is_idle(self) -> bool:
        """Whether no motion is queued or running."""
        ...

    def joints_deg(self) -> np.ndarray:
        """Measured joint positions, deg (6,)."""
        ...

    def pose(self) -> np.ndarray:
        """Measured TCP pose ``[x, y, z (mm), alpha, beta, gamma (deg)]`` (6,)."""
        ...

    def cart_vel(self) -> np.ndarray:
        """TCP velocity as GetRtCartVel: ``[vx, vy, vz (mm/s), wx, wy, wz (deg/s)]``."""
        ...

    def stop(self) -> None:
        """Zero velocity now and clears queued motion (the arm stays activated)."""
        ...

    def close(self) -> None:
        """Stops and releases the arm; safe to call twice."""
        ...


@runtime_checkable
class Camera(Protocol):
    """A camera that always hands out its newest frame."""

    @property
    def size_hw(self) -> tuple[int, int]:
        """Image size ``(height, width)`` in px."""
        ...

    def read(self) -> Frame:
        """The newest frame (RGB uint8) and its timestamp."""
        ...

    def close(self) -> None:
        """Releases the camera; safe to call twice."""
        ...


@runtime_checkable
class ForceSensor(Protocol):
    """A 6-axis force/torque sensor, readings in its own frame."""

    def read(self) -> Wrench:
        """The newest tared wrench."""
        ...

    def tare(self) -> None:
        """Takes the current reading as zero."""
        ...

    def close(self) -> None:
        """Releases the sensor; safe to call twice."""
        ...


class WallClock:
    """Real time: ``time.monotonic`` and ``time.sleep``."""

    def now(self) -> float:
        """Monotonic wall time, s."""
        return time.monotonic()

    def sleep(self, duration_s: float) -> None:
        """Sleeps ``duration_s`` seconds of wall time (no-op if <= 0)."""
        if duration_s > 0:
            time.sleep(duration_s)
