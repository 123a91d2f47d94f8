"""The simulated Meca500 cell (MuJoCo): world, robot, camera, force sensor, clock.

Typical use goes through :func:`servonet.rig.open_rig`; directly::

    world = SimWorld(WorldConfig())
    clock = SimClock(world.lock, 0.002)
    robot = SimRobot(SimRobotConfig(), world, clock)
    robot.move_pose([255, 0, 190, 0, 90, 0])
    robot.wait_idle(10)
    world.place_die(255, 0, 0)
    image = SimCamera(SimCameraConfig(), world, clock).read().image
"""

from servonet.sim.camera import SimCamera
from servonet.sim.clock import SimClock
from servonet.sim.config import (
    SimCameraConfig,
    SimForceSensorConfig,
    SimRobotConfig,
    WorldConfig,
    WrenchSegment,
)
from servonet.sim.force import SimForceSensor
from servonet.sim.model import build_mjcf, endoscope_intrinsics
from servonet.sim.robot import RobotStatus, SimRobot
from servonet.sim.world import SimWorld

__all__ = [
    "SimWorld",
    "SimRobot",
    "RobotStatus",
    "SimCamera",
    "SimClock",
    "SimForceSensor",
    "WorldConfig",
    "SimRobotConfig",
    "SimCameraConfig",
    "SimForceSensorConfig",
    "WrenchSegment",
    "build_mjcf",
    "endoscope_intrinsics",
]
