"""Hardware adapters behind the :mod:`servonet.devices` protocols.

- :class:`Meca500Robot`: the Meca500 through mecademicpy (``robot=meca500``);
- :class:`UsbCamera`: a USB endoscope or stream through OpenCV (``camera=usb``);
- :class:`BotaForceSensor`: a Bota F/T sensor through bota-driver (``force_sensor=bota``);
- :class:`OperatorPrompt`: the real rig's target placement (live view PNG + Enter).

Names are imported on first use: the vendor SDKs (mecademicpy, bota-driver; the
``servonet[hardware]`` extra) load only when an adapter is used, so ``servonet.hardware.config``
(read by every CLI's schema registration) works without them.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "BotaForceSensor": "servonet.hardware.bota",
    "BotaConfig": "servonet.hardware.config",
    "Meca500Config": "servonet.hardware.config",
    "UsbCameraConfig": "servonet.hardware.config",
    "Meca500Robot": "servonet.hardware.meca500",
    "OperatorPrompt": "servonet.hardware.operator",
    "UsbCamera": "servonet.hardware.usb_camera",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
