"""Rig factories of the hardware kinds: ``robot: meca500``, ``camera: usb``, ``force_sensor: bota``.

Registered in :mod:`servonet.rig`'s factory tables; each validates its config
node against its schema and registers the device's ``close`` with the rig, so
leaving the rig stops and releases everything, also on exceptions.
"""

from __future__ import annotations

from typing import Any

from servonet.hardware.bota import BotaForceSensor
from servonet.hardware.config import BotaConfig, Meca500Config, UsbCameraConfig
from servonet.hardware.meca500 import Meca500Robot
from servonet.hardware.operator import OperatorPrompt
from servonet.hardware.usb_camera import UsbCamera
from servonet.rig import RigContext, as_schema

__all__ = ["meca500_robot", "usb_camera", "bota_force_sensor"]


def meca500_robot(node: Any, ctx: RigContext) -> Meca500Robot:
    """Connects, activates and homes the Meca500 (like the sim arm, the rig hands out a
    robot ready to move, its velocity timeout set); target placement becomes an operator prompt."""
    cfg = as_schema(node, Meca500Config)
    robot = Meca500Robot(cfg)
    ctx.stack.callback(robot.close)
    robot.activate_and_home()
    ctx.make_prompt = lambda camera: OperatorPrompt(camera, cfg.target_snapshot_dir, cfg.confirm_target_placement)
    return robot


def usb_camera(node: Any, ctx: RigContext) -> UsbCamera:
    """Opens the USB camera / stream."""
    camera = UsbCamera(as_schema(node, UsbCameraConfig))
    ctx.stack.callback(camera.close)
    return camera


def bota_force_sensor(node: Any, ctx: RigContext) -> BotaForceSensor:
    """Configures, tares and starts the Bota sensor."""
    sensor = BotaForceSensor(as_schema(node, BotaConfig))
    ctx.stack.callback(sensor.close)
    return sensor
