"""Rig factories of the simulated kinds: ``robot: sim``, ``camera: sim``, ``force_sensor: sim``.

Listed in :mod:`servonet.rig`'s factory tables. The simulated devices of one
rig share one :class:`~servonet.sim.world.SimWorld` and one
:class:`~servonet.sim.clock.SimClock`, built from ``cfg.world`` by the first
simulated device; each factory validates its node against its schema and
registers the device's ``close`` with the rig.
"""

from __future__ import annotations

from typing import Any

from servonet.config_utils import as_schema
from servonet.factory import RigContext, config_node
from servonet.sim.camera import SimCamera
from servonet.sim.clock import SimClock
from servonet.sim.config import SimCameraConfig, SimForceSensorConfig, SimRobotConfig
from servonet.sim.force import SimForceSensor
from servonet.sim.robot import SimRobot
from servonet.sim.world import SimWorld
from servonet.sim.world_config import WorldConfig

__all__ = ["sim_camera", "sim_force_sensor", "sim_robot", "sim_world"]


def sim_world(ctx: RigContext) -> tuple[SimWorld, SimClock]:
    """The rig's shared SimWorld + SimClock, built on first use from ``cfg.world``."""
    if ctx.world is None:
        node = config_node(ctx.cfg, "world")
        wcfg = as_schema(node if node is not None else {}, WorldConfig)
        ctx.world = SimWorld(wcfg)
        ctx.stack.callback(ctx.world.close)
        ctx.clock = SimClock(ctx.world.lock, wcfg.substep_s, wcfg.realtime)
        ctx.stack.callback(ctx.clock.stop_background)
    return ctx.world, ctx.clock


def sim_robot(node: Any, ctx: RigContext) -> SimRobot:
    """The kinematic Meca500 in the rig's world."""
    world, clock = sim_world(ctx)
    robot = SimRobot(as_schema(node, SimRobotConfig), world, clock)
    ctx.stack.callback(robot.close)
    return robot


def sim_camera(node: Any, ctx: RigContext) -> SimCamera:
    """The rendered endoscope of the rig's world."""
    world, clock = sim_world(ctx)
    camera = SimCamera(as_schema(node, SimCameraConfig), world, clock)
    ctx.stack.callback(camera.close)
    return camera


def sim_force_sensor(node: Any, ctx: RigContext) -> SimForceSensor:
    """The scripted wrench sensor on the rig's clock."""
    _, clock = sim_world(ctx)
    sensor = SimForceSensor(as_schema(node, SimForceSensorConfig), clock)
    ctx.stack.callback(sensor.close)
    return sensor
