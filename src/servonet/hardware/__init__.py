"""Hardware adapters behind the :mod:`servonet.devices` protocols.

- :class:`Meca500Robot`: the Meca500 through mecademicpy (``robot=meca500``);
- :class:`UsbCamera`: a USB endoscope or stream through OpenCV (``camera=usb``);
- :class:`BotaForceSensor`: a Bota F/T sensor through bota-driver (``force_sensor=bota``);
- :class:`OperatorPrompt`: the real rig's target placement (live view PNG + Enter).
"""

from servonet.hardware.bota import BotaForceSensor
from servonet.hardware.config import BotaConfig, Meca500Config, UsbCameraConfig
from servonet.hardware.meca500 import Meca500Robot
from servonet.hardware.operator import OperatorPrompt
from servonet.hardware.usb_camera import UsbCamera

__all__ = [
    "Meca500Robot",
    "UsbCamera",
    "BotaForceSensor",
    "OperatorPrompt",
    "Meca500Config",
    "UsbCameraConfig",
    "BotaConfig",
]
