"""The rig: robot, camera, force sensor and clock behind one context manager.

``open_rig(cfg)`` reads ``cfg.robot.kind`` (``sim`` | ``meca500``),
``cfg.camera.kind`` (``sim`` | ``usb``) and ``cfg.force_sensor.kind``
(``none`` | ``sim`` | ``bota``) and builds each device with the factory
registered for its kind in ``ROBOT_FACTORIES``, ``CAMERA_FACTORIES`` and
``FORCE_SENSOR_FACTORIES``. The factories live with their devices
(:mod:`servonet.sim.factories`, :mod:`servonet.hardware.factories`, under the
contract of :mod:`servonet.factory`); adding a backend is one factory function
and one dictionary entry here. Sim devices share one
:class:`~servonet.sim.SimWorld` and one :class:`~servonet.sim.SimClock` (built
from ``cfg.world`` when any device is simulated); a rig without simulated
devices uses the wall clock.

Leaving the context stops the robot (zero velocity) and closes every device,
also on exceptions::

    with open_rig(cfg) as rig:
        rig.place_target(255, 0, 0)
        rig.robot.move_pose([255, 0, 190, 0, 90, 0])
        rig.robot.wait_idle(10)
        frame = rig.camera.read()
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from typing import Any

from omegaconf import DictConfig

from servonet.config_utils import validate_config
from servonet.devices import Camera, Clock, ForceSensor, Robot, WallClock
from servonet.errors import ConfigError
from servonet.factory import Factory, RigContext, config_node
from servonet.hardware import factories as hardware_factories
from servonet.sim import factories as sim_factories

__all__ = [
    "CAMERA_FACTORIES",
    "FORCE_SENSOR_FACTORIES",
    "ROBOT_FACTORIES",
    "Rig",
    "open_rig",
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


def _kind(cfg: Any, key: str, default: str | None = None) -> str:
    node = config_node(cfg, key)
    if node is None:
        if default is not None:
            return default
        raise ConfigError(f"config has no '{key}' node; add e.g. '{key}: sim' to the defaults")
    kind = node.get("kind") if isinstance(node, (dict, DictConfig)) else getattr(node, "kind", None)
    if kind is None:
        raise ConfigError(f"config node '{key}' has no 'kind'")
    return str(kind)


def _no_force_sensor(node: Any, ctx: RigContext) -> None:
    return None


ROBOT_FACTORIES: dict[str, Factory] = {"sim": sim_factories.sim_robot, "meca500": hardware_factories.meca500_robot}
CAMERA_FACTORIES: dict[str, Factory] = {"sim": sim_factories.sim_camera, "usb": hardware_factories.usb_camera}
FORCE_SENSOR_FACTORIES: dict[str, Factory] = {
    "none": _no_force_sensor,
    "sim": sim_factories.sim_force_sensor,
    "bota": hardware_factories.bota_force_sensor,
}


def _build(factories: dict, cfg: Any, key: str, ctx: RigContext, default: str | None = None) -> Any:
    kind = _kind(cfg, key, default)
    if kind not in factories:
        raise ConfigError(f"{key}.kind={kind!r} is not one of {sorted(factories)}")
    return factories[kind](config_node(cfg, key), ctx)


@contextmanager
def open_rig(cfg: Any) -> Iterator[Rig]:
    """Opens robot, camera, force sensor (and the sim world) from a config.

    Args:
        cfg: config with nodes ``robot``, ``camera``, optional ``force_sensor``
            (default none) and, for simulated devices, ``world``.

    Yields:
        The :class:`Rig`. On exit the robot is stopped and everything closed.

    Raises:
        ConfigError: a device setting out of range, before any device is opened.
    """
    validate_config(cfg, ("robot", "camera", "force_sensor", "world"))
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
