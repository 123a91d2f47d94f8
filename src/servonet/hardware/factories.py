"""Rig factories of the hardware kinds: ``robot: meca500``, ``camera: usb``, ``force_sensor: bota``.

Listed in :mod:`servonet.rig`'s factory tables; each validates its config
node against its schema and registers the device's ``close`` with the rig, so
leaving the rig stops and releases everything, also on exceptions.

The adapters are imported when a factory runs, not with this module: the
vendor SDKs are the optional ``servonet[hardware]`` extra, so a simulated rig
(and :mod:`servonet.rig` itself) works without them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from servonet.config_utils import as_schema
from servonet.factory import RigContext
from servonet.hardware.config import BotaConfig, Meca500Config, UsbCameraConfig

if TYPE_CHECKING:
    from servonet.hardware.bota import BotaForceSensor
    from servonet.hardware.meca500 import Meca500Robot
    from servonet.hardware.usb_camera import UsbCamera

__all__ = ["bota_force_sensor", "meca500_robot", "usb_camera"]


def meca500_robot(node: Any, ctx: RigContext) -> Meca500Robot:
    """Connects, activates and homes the Meca500; target placement becomes an operator prompt.

    Like the sim arm, the rig hands out a robot ready to move, its velocity timeout set.
    """
    from servonet.hardware.meca500 import Meca500Robot
    from servonet.hardware.operator import OperatorPrompt

    cfg = as_schema(node, Meca500Config)
    robot = Meca500Robot(cfg)
    ctx.stack.callback(robot.close)
    robot.activate_and_home()
    ctx.make_prompt = lambda camera: OperatorPrompt(camera, cfg.target_snapshot_dir, cfg.confirm_target_placement)
    return robot


def usb_camera(node: Any, ctx: RigContext) -> UsbCamera:
    """Opens the USB camera / stream."""
    from servonet.hardware.usb_camera import UsbCamera

    camera = UsbCamera(as_schema(node, UsbCameraConfig))
    ctx.stack.callback(camera.close)
    return camera


def bota_force_sensor(node: Any, ctx: RigContext) -> BotaForceSensor:
    """Configures, tares and starts the Bota sensor."""
    from servonet.hardware.bota import BotaForceSensor

    sensor = BotaForceSensor(as_schema(node, BotaConfig))
    ctx.stack.callback(sensor.close)
    return sensor
