"""The simulated Meca500 cell (MuJoCo): world, robot, camera, force sensor, clock.

Typical use goes through :func:`servonet.rig.open_rig`; directly::

    world = SimWorld(WorldConfig())
    clock = SimClock(world.lock, 0.002)
    robot = SimRobot(SimRobotConfig(), world, clock)
    robot.move_pose([255, 0, 190, 0, 90, 0])
    robot.wait_idle(10)
    world.place_die(255, 0, 0)
    image = SimCamera(SimCameraConfig(), world, clock).read().image

Names are imported on first use, so ``servonet.sim.config`` (read by every CLI's schema
registration) does not load MuJoCo.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "SimCamera": "servonet.sim.camera",
    "SimClock": "servonet.sim.clock",
    "SimCameraConfig": "servonet.sim.config",
    "SimForceSensorConfig": "servonet.sim.config",
    "SimRobotConfig": "servonet.sim.config",
    "WorldConfig": "servonet.sim.world_config",
    "WrenchSegment": "servonet.sim.config",
    "SimForceSensor": "servonet.sim.force",
    "build_mjcf": "servonet.sim.model",
    "endoscope_intrinsics": "servonet.sim.model",
    "RobotStatus": "servonet.sim.robot",
    "SimRobot": "servonet.sim.robot",
    "SimWorld": "servonet.sim.world",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
