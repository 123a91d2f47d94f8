"""The Meca500 protocol twin: the simulated arm behind the real TCP protocol.

- :class:`TwinServer`: control port (+ monitoring port for firmware 8.4.x), the
  Connect handshake, status pushes, checkpoints, the cyclic real-time stream;
- :class:`TwinArm`: the controller state machine (queue, pause/clear, errors);
- :class:`MjpegServer`: the endoscope frames as an MJPEG HTTP stream;
- :class:`TwinConfig`: the ``servonet-twin`` schema;
- :func:`open_twin`: all of it on the simulated rig, in real time (a :class:`Twin`).

Names are imported on first use, so ``servonet.twin.config`` (read by every CLI's schema
registration) does not load the simulated world.
"""

from servonet._lazy import lazy_exports

_EXPORTS = {
    "ArmDefaults": "servonet.twin.arm",
    "TwinArm": "servonet.twin.arm",
    "TwinConfig": "servonet.twin.config",
    "MjpegServer": "servonet.twin.mjpeg",
    "open_twin": "servonet.twin.runner",
    "Twin": "servonet.twin.runner",
    "TwinServer": "servonet.twin.server",
}

__all__, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
