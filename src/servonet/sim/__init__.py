"""The simulated Meca500 cell (MuJoCo): world, robot, camera, force sensor, clock.

Typical use goes through :func:`servonet.rig.open_rig`; directly::

    world = SimWorld(WorldConfig())
    clock = SimClock(world.lock, 0.002)
    robot = SimRobot(SimRobotConfig(), world, clock)
    robot.move_pose([255, 0, 190, 0, 90, 0])
    robot.wait_idle(10)
    world.place_die(255, 0, 0)
    image = SimCamera(SimCameraConfig(), world, clock).read().image

A varied world (``world.randomize``: die, light, table, camera, latency, mount,
clutter) is drawn from a seed: ``world.vary(seed)``; ``world.reset_variation()``
goes back to the nominal one.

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
    "WorldState": "servonet.sim.world",
    "SensorEffects": "servonet.sim.sensor",
    "Variation": "servonet.sim.variation",
    "draw_variation": "servonet.sim.variation",
    "FACTORS": "servonet.sim.variation_config",
    "RandomizeConfig": "servonet.sim.variation_config",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
