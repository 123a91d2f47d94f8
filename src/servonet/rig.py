"""The rig: robot, camera, force sensor and clock behind one context manager.

``open_rig(cfg)`` reads ``cfg.robot.kind`` (``sim`` | ``meca500``),
``cfg.camera.kind`` (``sim`` | ``usb``) and ``cfg.force_sensor.kind``
(``none`` | ``sim`` | ``bota``) and builds each device with the factory
registered for its kind in ``ROBOT_FACTORIES``, ``CAMERA_FACTORIES`` and
``FORCE_SENSOR_FACTORIES``. Adding a backend is one factory function and one
dictionary entry. Sim devices share one :class:`~servonet.sim.SimWorld` and one
:class:`~servonet.sim.SimClock` (built from ``cfg.world`` when any device is
simulated); a rig without simulated devices uses the wall clock.

Leaving the context stops the robot (zero velocity) and closes every device,
also on exceptions::

    with open_rig(cfg) as rig:
        rig.place_target(255, 0, 0)
        rig.robot.move_pose([255, 0, 190, 0, 90, 0])
        rig.robot.wait_idle(10)
        frame = rig.camera.read()
"""

from __future__ import annotations

from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

from omegaconf import DictConfig, OmegaConf

from servonet.devices import Camera, Clock, ForceSensor, Robot, WallClock
from servonet.errors import ConfigError

__all__ = [
    "Rig",
    "RigContext",
    "open_rig",
    "as_schema",
    "ROBOT_FACTORIES",
    "CAMERA_FACTORIES",
    "FORCE_SENSOR_FACTORIES",
]


@dataclass
class Rig:
    """Everything above the device boundary drives.

    Attributes:
        robot, camera, force_sensor (None without one), clock: the devices.
        world: the :class:`~servonet.sim.SimWorld` in simulation, None on hardware.
        prompt: how real rigs ask the operator to move the target (default: input()).
    """

    robot: Robot
    camera: Camera
    force_sensor: ForceSensor | None
    clock: Clock
    world: Any = None
    prompt: Callable[[str], Any] = field(default=input, repr=False)

    def place_target(self, x_mm: float, y_mm: float, yaw_deg: float = 0.0) -> None:
        """Puts the die at (x, y) mm, yaw deg: sim places it; real rigs ask the operator."""
        if self.world is not None:
            self.world.place_die(x_mm, y_mm, yaw_deg)
        else:
            self.prompt(
                f"Place the die five-up at x={x_mm:.1f} mm, y={y_mm:.1f} mm, yaw={yaw_deg:.1f} deg, then press Enter"
            )

    def clear_target(self) -> None:
        """Removes the die: sim takes it out; real rigs ask the operator."""
        if self.world is not None:
            self.world.remove_die()
        else:
            self.prompt("Remove the die from the workspace, then press Enter")


@dataclass
class RigContext:
    """What factories share while a rig is opened.

    Attributes:
        cfg: the whole config (nodes robot, camera, force_sensor, world).
        stack: closes devices in reverse order when the rig closes.
        world, clock: the shared simulated world and clock (None without sim devices).
    """

    cfg: Any
    stack: ExitStack
    world: Any = None
    clock: Any = None
    make_prompt: Callable[[Camera], Callable[[str], Any]] | None = None  # real robots: operator prompt


def as_schema(node: Any, schema: type) -> Any:
    """A config node (dataclass, dict or DictConfig) as a validated ``schema`` instance.

    Raises:
        ConfigError: a key is unknown or a value has the wrong type.
    """
    if isinstance(node, schema):
        return node
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
        return OmegaConf.to_object(merged)
    except Exception as exc:  # omegaconf raises several error types
        raise ConfigError(f"config for {schema.__name__} is invalid: {exc}") from exc


def _node(cfg: Any, key: str) -> Any:
    value = cfg.get(key) if isinstance(cfg, (dict, DictConfig)) else getattr(cfg, key, None)
    return value


def _kind(cfg: Any, key: str, default: str | None = None) -> str:
    node = _node(cfg, key)
    if node is None:
        if default is not None:
            return default
        raise ConfigError(f"config has no '{key}' node; add e.g. '{key}: sim' to the defaults")
    kind = node.get("kind") if isinstance(node, (dict, DictConfig)) else getattr(node, "kind", None)
    if kind is None:
        raise ConfigError(f"config node '{key}' has no 'kind'")
    return str(kind)


# ------------------------------------------------------------- sim factories
def _sim_world(ctx: RigContext):
    """The shared SimWorld + SimClock, built on first use from ``cfg.world``."""
    if ctx.world is None:
        from servonet.sim import SimClock, SimWorld, WorldConfig

        node = _node(ctx.cfg, "world")
        wcfg = as_schema(node if node is not None else {}, WorldConfig)
        ctx.world = SimWorld(wcfg)
        ctx.stack.callback(ctx.world.close)
        ctx.clock = SimClock(ctx.world.lock, wcfg.substep_s, wcfg.realtime)
        ctx.stack.callback(ctx.clock.stop_background)
    return ctx.world, ctx.clock


def _sim_robot(node: Any, ctx: RigContext) -> Robot:
    from servonet.sim import SimRobot, SimRobotConfig

    world, clock = _sim_world(ctx)
    robot = SimRobot(as_schema(node, SimRobotConfig), world, clock)
    ctx.stack.callback(robot.close)
    return robot


def _sim_camera(node: Any, ctx: RigContext) -> Camera:
    from servonet.sim import SimCamera, SimCameraConfig

    world, clock = _sim_world(ctx)
    camera = SimCamera(as_schema(node, SimCameraConfig), world, clock)
    ctx.stack.callback(camera.close)
    return camera


def _sim_force_sensor(node: Any, ctx: RigContext) -> ForceSensor:
    from servonet.sim import SimForceSensor, SimForceSensorConfig

    _, clock = _sim_world(ctx)
    sensor = SimForceSensor(as_schema(node, SimForceSensorConfig), clock)
    ctx.stack.callback(sensor.close)
    return sensor


def _no_force_sensor(node: Any, ctx: RigContext) -> None:
    return None


# -------------------------------------------------------- hardware factories
def _meca500_robot(node: Any, ctx: RigContext) -> Robot:
    from servonet.hardware.factories import meca500_robot

    return meca500_robot(node, ctx)


def _usb_camera(node: Any, ctx: RigContext) -> Camera:
    from servonet.hardware.factories import usb_camera

    return usb_camera(node, ctx)


def _bota_force_sensor(node: Any, ctx: RigContext) -> ForceSensor:
    from servonet.hardware.factories import bota_force_sensor

    return bota_force_sensor(node, ctx)


ROBOT_FACTORIES: dict[str, Callable[[Any, RigContext], Robot]] = {"sim": _sim_robot, "meca500": _meca500_robot}
CAMERA_FACTORIES: dict[str, Callable[[Any, RigContext], Camera]] = {"sim": _sim_camera, "usb": _usb_camera}
FORCE_SENSOR_FACTORIES: dict[str, Callable[[Any, RigContext], ForceSensor | None]] = {
    "none": _no_force_sensor,
    "sim": _sim_force_sensor,
    "bota": _bota_force_sensor,
}


def _build(factories: dict, cfg: Any, key: str, ctx: RigContext, default: str | None = None):
    kind = _kind(cfg, key, default)
    if kind not in factories:
        raise ConfigError(f"{key}.kind={kind!r} is not one of {sorted(factories)}")
    return factories[kind](_node(cfg, key), ctx)


@contextmanager
def open_rig(cfg: Any) -> Iterator[Rig]:
    """Opens robot, camera, force sensor (and the sim world) from a config.

    Args:
        cfg: config with nodes ``robot``, ``camera``, optional ``force_sensor``
            (default none) and, for simulated devices, ``world``.

    Yields:
        The :class:`Rig`. On exit the robot is stopped and everything closed.
    """
    with ExitStack() as stack:
        ctx = RigContext(cfg=cfg, stack=stack)
        robot = _build(ROBOT_FACTORIES, cfg, "robot", ctx)
        camera = _build(CAMERA_FACTORIES, cfg, "camera", ctx)
        force_sensor = _build(FORCE_SENSOR_FACTORIES, cfg, "force_sensor", ctx, default="none")
        clock = ctx.clock if ctx.clock is not None else WallClock()
        rig = Rig(
            robot=robot,
            camera=camera,
            force_sensor=force_sensor,
            clock=clock,
            world=ctx.world,
            prompt=ctx.make_prompt(camera) if ctx.make_prompt is not None else input,
        )
        try:
            yield rig
        finally:
            robot.stop()
